# C declarations of event.py: the engine's state as classes with C fields, and the
# helpers the handlers call at C level; see docs/design.md, "The compiled core".

from ripna_events.engines.common cimport Craft
from ripna_events.engines.queue cimport EventQueue
from ripna_events.geometry.conflict cimport LawView, Search
from ripna_events.geometry.relative cimport Motion, Relative
from ripna_events.geometry.segments cimport Track


cdef class _Aircraft(Craft):
    cdef readonly double end, last_decision
    cdef readonly long version, threat
    cdef readonly bint avoiding
    cdef readonly object mode, chain
    cdef readonly set nbrs
    cdef readonly dict pairs
    cdef readonly Motion motion
    cdef readonly Track track


cdef class _Pair:
    cdef readonly _Aircraft a, b
    cdef readonly long version
    cdef readonly bint sensor, conflict
    cdef readonly object incident
    cdef readonly double last


cdef class _Config:
    cdef readonly object p, law, trigger, preempts
    cdef readonly long seed, max_per_instant
    cdef readonly bint keep, grid, synchronous, noisy, uses_neighbours, sensor_trigger
    cdef readonly bint conflict_trigger
    cdef readonly double near_miss, r_sen, root_tol, tau, capture, broadphase_period
    cdef readonly double vmax, watch, delta, t0
    cdef readonly Search search


cdef class _Airspace:
    cdef dict air
    cdef long next_id
    cdef double next_refresh
    cdef object snapshot
    cdef list recent


cdef class _Record:
    cdef list incidents, counts
    cdef dict flights, chains, modes
    cdef double min_sep
    cdef long stale, repairs


cdef class EventEngine:
    cdef object progress, traffic, result
    cdef readonly _Config cfg
    cdef _Airspace space
    cdef _Record rec
    cdef EventQueue q
    cdef readonly double now, window_end
    cdef list observers, handlers
    cdef bint started, ended
    cdef double end, wall, cpu, same_t
    cdef long same_n, popped

    cdef _observe(self, _Aircraft other, double t)
    cdef list _truth(self, _Aircraft ac, double t)
    cdef _decide(self, _Aircraft ac, double t)
    cdef double _tick_after(self, double t)
    cdef double _tick_at_or_after(self, double t)
    cdef _Aircraft _enter(self, double t)
    cdef list _spawn_candidates(self, double x, double y, double t, double track)
    cdef _set_segment(self, _Aircraft ac, double t, object seg, double end, str mode,
                      bint avoiding, long threat)
    cdef _chain_append(self, _Aircraft ac, double t)
    cdef _predict_arrival(self, _Aircraft ac, double t)
    cdef _predict_pair(self, _Pair pair, double t)
    cdef _push_crossings(self, _Pair pair, Relative rel, double radius, object in_kind,
                         object out_kind, double t, double lo, double hi)
    cdef _predict_conflict(self, _Pair pair, double t, double hi, Relative rel=*)
    cdef LawView _law_sees(self, _Aircraft a, _Aircraft b)
    cdef bint _reacts(self, _Aircraft ac, _Aircraft other, double t) except -1
    cdef _repair(self, _Pair pair, double d, double t)
    cdef _account(self, _Pair pair, double t)
    cdef _open(self, _Pair pair, double t, bint spawn_born)
    cdef _close(self, _Pair pair, double t, bint censored)
    cdef _set_sensor(self, _Pair pair, bint inside)
    cdef _Pair _pair_of(self, object e)
    cdef bint _may_decide(self, _Aircraft ac, double t)
    cdef _ask_both(self, _Pair pair, double t)
    cdef _lost_threat(self, _Aircraft ac, long gone, double t)
