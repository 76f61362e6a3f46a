# C declarations of event.py: the engine's state as classes with C fields, and the
# helpers the handlers call at C level; see docs/design.md, "The compiled core".

from ripna_events.engines.common cimport Craft
from ripna_events.engines.queue cimport EventQueue
from ripna_events.geometry.conflict cimport LawView
from ripna_events.geometry.relative cimport Motion, Relative
from ripna_events.geometry.segments cimport Track


cdef class _Aircraft(Craft):
    cdef public double end, last_decision
    cdef public long version, threat
    cdef public bint avoiding
    cdef public object mode, chain
    cdef public set nbrs
    cdef public dict pairs
    cdef public Motion motion
    cdef public Track track


cdef class _Pair:
    cdef public _Aircraft a, b
    cdef public long version
    cdef public bint sensor, conflict
    cdef public object incident
    cdef public double last


cdef class EventEngine:
    cdef public object p, progress, law, traffic, trigger, window_start, preempts
    cdef public EventQueue q
    cdef public long seed, next_id, stale, repairs, max_per_instant
    cdef public bint record, grid, synchronous, noisy, uses_neighbours, sensor_trigger, conflict_trigger
    cdef public double vmax, watch, next_refresh, window_end, min_sep, now, delta, t0
    cdef public double near_miss, r_sen, r_des, root_tol, tau, w_floor, zem_margin
    cdef public double flat_zem, flat_w, capture, broadphase_period
    cdef public object snapshot
    cdef public list recent
    cdef public dict air, flights, chains, modes
    cdef public list incidents, counts
    cdef public list observers, handlers
    cdef public bint started, ended
    cdef public object result
    cdef public double end, wall, cpu, same_t
    cdef public long same_n, popped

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
