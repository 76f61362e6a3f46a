# C declarations of conflict.py, for the compiled event engine that cimports them; see
# docs/design.md, "The compiled core".

from ripna_events.geometry.relative cimport Relative
from ripna_events.geometry.segments cimport Track


cdef class View:
    cpdef bint holds(self, double t)


cdef class LawView(View):
    cdef Track ta, tb
    cdef double va, vb, r_des, w_floor, zem_margin


cdef LawView law_view(Track ta, Track tb, double va, double vb, double r_des,
                      double w_floor, double zem_margin)
cdef object _first_conflict(Relative rel, View view, double r_des, double t_lo,
                            double t_hi, double tol, double zem_margin, double w_floor,
                            double flat_zem, double flat_w, double grid_t0,
                            double grid_tau)
cpdef long tick_index(double t0, double tau, double t)
