# C declarations of segments.py, for the compiled modules that cimport it; see
# docs/design.md, "The compiled core".

cdef class Record:
    cdef void _set(self, tuple values) except *


cpdef object record(object cls, tuple values)
cpdef tuple fields(object value)
cpdef double wrap_angle(double a)
cpdef segment_from_state(double t, double x, double y, double psi, double v, double u)
cdef (double, double, double) line_pose(double t0, double x0, double y0, double psi,
                                        double v, double t)
cdef (double, double, double) arc_pose(double t0, double cx, double cy, double r,
                                       double sense, double phase0, double v, double t)


cdef class Track:
    cdef readonly bint arc
    cdef readonly double t0, x, y, angle, r, sense, v
    cdef double last_t, last_x, last_y, last_psi

    cdef (double, double, double) pose(self, double t)
    cdef double turn_rate(self)


cdef Track track_of(object seg)
