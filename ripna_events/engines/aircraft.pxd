# C declarations of aircraft.py: the event engine's decisions and aircraft handlers,
# called at C level; see docs/design.md, "The compiled core".

from ripna_events.engines.pairs cimport Aircraft, Pair, PairWork


cdef class AircraftWork(PairWork):
    cdef _decide(self, Aircraft ac, double t)
    cdef _set_segment(self, Aircraft ac, double t, object seg, double end, str mode,
                      bint avoiding, long threat)
    cdef _report(self, Aircraft ac, double t, object seg, str mode, long threat)
    cdef bint _may_decide(self, Aircraft ac, double t)
    cdef _ask_both(self, Pair pair, double t)
    cdef _answer_onset(self, Aircraft ac, Aircraft other, double t)
    cdef _lost_threat(self, Aircraft ac, long gone, double t)
    cdef bint _spawn_blocked(self, double t) except -1
    cdef Aircraft _enter(self, double t)
    cdef list _spawn_candidates(self, double x, double y, double t, double track)
    cdef bint _decision(self, double t, long a_id, long version) except -1
    cdef bint _arrival(self, double t, long a_id, long version) except -1
    cdef bint _spawn(self, double t) except -1
    cdef bint _broadphase(self, double t) except -1
