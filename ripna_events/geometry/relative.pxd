# C declarations of relative.py, for the compiler and for the compiled modules that
# cimport it (approach, conflict); see docs/design.md, "The compiled core".

from ripna_events.geometry.segments cimport Track

cpdef double hypot(double x, double y)
cdef double _distance(Motion ma, Motion mb, double t)
cpdef double separation(Motion ma, Motion mb, double t)
cpdef bint far_apart(Motion ma, Motion mb, double t, double radius)
cpdef Motion motion(object seg)
cdef Motion motion_of(Track track)
cdef Relative relative_of(object a, object b, Motion ma, Motion mb)


cdef class Motion:
    cdef readonly double v, acc, jerk, snap, px, py, vx, vy, t0, r, th0, om
    cdef double last_t, last_cos, last_sin


cdef class Relative:
    cdef readonly object a, b
    cdef readonly Motion ma, mb
    cdef readonly double lipschitz, accel, jerk, snap, speed_floor
    cdef readonly bint straight

    cdef void _fill(self, object a, object b, Motion ma, Motion mb)
    cdef void _in_step(self, double om)
    cpdef (double, double) wave_bounds(self, int k, int k2)
    cpdef (double, double, double, double, double, double, double, double) at(self, double t)
    cpdef (double, double, double, double) local(
        self, (double, double, double, double, double, double, double, double) k, double hw)
    cpdef double distance(self, double t)
