# C declarations of views.py, for the compiled modules that cimport them (conflict, the
# event engine); see docs/design.md, "The compiled core".

cimport cython

from ripna_events.geometry.relative cimport Relative
from ripna_events.geometry.segments cimport Track


cdef class View:
    cpdef bint holds(self, double t)


@cython.final
cdef class _FunctionView(View):
    cdef object fn


@cython.final
cdef class _RelativeView(View):
    cdef Relative rel
    cdef double r_des, w_floor, zem_margin


cdef class LawView(View):
    cdef Track ta, tb
    cdef double va, vb, r_des, w_floor, zem_margin


cdef class Search:
    cdef readonly double r_des, tol, zem_margin, w_floor, flat_zem, flat_w, grid_t0, grid_tau


cdef LawView law_view(Track ta, Track tb, double va, double vb, Search search)
