# C declarations of conflict.py, for the compiled event engine that cimports them; see
# docs/design.md, "The compiled core".

from ripna_events.geometry.relative cimport Relative
from ripna_events.geometry.segments cimport Track


cdef class View:
    cpdef bint holds(self, double t)


cdef class LawView(View):
    cdef Track ta, tb
    cdef double va, vb, r_des, w_floor, zem_margin


cdef class Search:
    cdef readonly double r_des, tol, zem_margin, w_floor, flat_zem, flat_w, grid_t0, grid_tau


cdef LawView law_view(Track ta, Track tb, double va, double vb, Search search)
cdef object _first_conflict(Relative rel, View view, Search search, double t_lo,
                            double t_hi)
cpdef long tick_index(double t0, double tau, double t)
