# C declarations of pairs.py: the event engine's state as classes with C fields, and the
# helpers its handlers call at C level; see docs/design.md, "The compiled core".

from ripna_events.engines.common cimport Craft
from ripna_events.engines.queue cimport EventQueue
from ripna_events.geometry.views cimport LawView, Search
from ripna_events.geometry.relative cimport Motion, Relative
from ripna_events.geometry.segments cimport Track


cdef class Aircraft(Craft):
    cdef readonly double end, last_decision
    cdef readonly long version, threat
    cdef readonly bint avoiding
    cdef readonly object mode
    cdef readonly list nbrs
    cdef readonly dict pairs
    cdef readonly Motion motion
    cdef readonly Track track

    cdef void join(self, long j) except *
    cdef void leave(self, long j) except *


cdef class Pair:
    cdef readonly Aircraft a, b
    cdef readonly long version
    cdef readonly bint sensor, conflict
    cdef readonly object incident
    cdef readonly double last


cdef class Config:
    cdef readonly object p, law, trigger, preempts
    cdef readonly long seed, max_per_instant
    cdef readonly bint grid, synchronous, noisy, uses_neighbours, sensor_trigger
    cdef readonly bint conflict_trigger
    cdef readonly double near_miss, r_sen, root_tol, tau, capture, broadphase_period
    cdef readonly double vmax, watch, delta, t0
    cdef readonly double hysteresis, near_out, spawn_gap
    cdef readonly Search search


cdef class Airspace:
    cdef dict air
    cdef long next_id
    cdef double next_refresh
    cdef object snapshot
    cdef list recent


cdef class Record:
    cdef list incidents, counts
    cdef dict flights
    cdef double min_sep
    cdef long stale, repairs


cdef class PairWork:
    cdef readonly Config cfg
    cdef Airspace space
    cdef Record rec
    cdef EventQueue q
    cdef object traffic
    cdef list watchers
    cdef readonly object window_start
    cdef readonly double window_end

    cdef _observe(self, Aircraft other, double t)
    cdef list _truth(self, Aircraft ac, double t)
    cdef double _tick_after(self, double t)
    cdef double _tick_at_or_after(self, double t)
    cdef _predict_arrival(self, Aircraft ac, double t)
    cdef _predict_pair(self, Pair pair, double t)
    cdef _push_crossings(self, Pair pair, Relative rel, double radius, object in_kind,
                         object out_kind, double t, double lo, double hi)
    cdef Relative _push_hysteresis(self, Pair pair, double d, double reach, double t,
                                   double lo, double hi)
    cdef _predict_conflict(self, Pair pair, double t, double hi, Relative rel=*)
    cdef LawView _law_sees(self, Aircraft a, Aircraft b)
    cdef bint _reacts(self, Aircraft ac, Aircraft other, double t) except -1
    cdef _repair(self, Pair pair, double d, double t)
    cdef _account(self, Pair pair, double t)
    cdef _open(self, Pair pair, double t, bint spawn_born)
    cdef _close(self, Pair pair, double t, bint censored)
    cdef _set_sensor(self, Pair pair, bint inside)
    cdef Pair _pair_of(self, long a_id, long b_id, long version)
    cdef bint _near_in(self, double t, long a, long b, long version) except -1
    cdef bint _near_out(self, double t, long a, long b, long version) except -1
