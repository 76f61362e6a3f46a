# C declarations of dubins.py, for the compiled modules that cimport it (laws.navigation);
# see docs/design.md, "The compiled core".

from ripna_events.geometry.segments cimport Record


cdef class DubinsPlan(Record):
    cdef readonly str kind
    cdef readonly long sense
    cdef readonly double first_arc, handover, length

    cdef void _set(self, tuple values) except *


cpdef DubinsPlan plan(double x, double y, double psi, double v, double r, double dx, double dy,
           double eps=*, double straight_tol=*)
