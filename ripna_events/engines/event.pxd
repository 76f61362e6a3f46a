# C declarations of event.py: the kernel's state as C fields, over the engine's state and
# handlers (pairs.pxd, aircraft.pxd); see docs/design.md, "The compiled core".

from ripna_events.engines.aircraft cimport AircraftWork
from ripna_events.engines.pairs cimport Pair


cdef class EventEngine(AircraftWork):
    cdef object progress, result, recorder
    cdef readonly double now
    cdef list observers, handlers
    cdef bint started, ended
    cdef double end, wall, cpu, same_t
    cdef long same_n, popped

    cdef _step(self)
    cdef Pair _pair_of(self, object e)
