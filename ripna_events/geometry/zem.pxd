# C declarations of zem.py, for the compiler and for the compiled modules that cimport it
# (conflict); see docs/design.md, "The compiled core".

from ripna_events.geometry.segments cimport Record


cdef class Prediction(Record):
    cdef readonly double t_go, zem, los_rate

    cdef void _set(self, tuple values) except *


cpdef bint in_conflict(double rx, double ry, double wx, double wy, double r_des,
                       double w_floor=*, double zem_margin=*)
cpdef (double, double, double, double) relative_state(
    double xa, double ya, double psi_a, double va, double xb, double yb, double psi_b,
    double vb)
cpdef Prediction predict(double rx, double ry, double wx, double wy)
