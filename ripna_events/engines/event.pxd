# C declarations of event.py: the kernel's state as C fields, over the engine's state and
# handlers (pairs.pxd, aircraft.pxd); see docs/design.md, "The compiled core".

from ripna_events.engines.aircraft cimport AircraftWork
from ripna_events.engines.pairs cimport Pair


cdef class EventEngine(AircraftWork):
    cdef object progress, result, recorder
    cdef readonly double now
    cdef list observers
    cdef bint started, ended
    cdef double end, wall, cpu, same_t
    cdef long same_n, popped

    cdef _step(self)
    cdef bint _handle(self, double t, long kind, long a, long b, long version) except -1
    cdef _notify(self, double t, long kind, long a, long b, long seq, long version, bint live)
    cdef bint _sensor_in(self, double t, long a, long b, long version) except -1
    cdef bint _sensor_out(self, double t, long a, long b, long version) except -1
    cdef bint _conflict(self, double t, long a, long b, long version) except -1
