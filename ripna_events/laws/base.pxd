# C declarations of base.py: the records a law reads and builds, with read-only C fields,
# for the compiled laws and engines that cimport them; see docs/design.md, "The compiled
# core".

from ripna_events.geometry.segments cimport Record


cdef class Own(Record):
    cdef readonly long ident
    cdef readonly double t, x, y, psi, v, r_min

    cdef void _set(self, tuple values) except *


cdef class Observation(Record):
    cdef readonly long ident
    cdef readonly double x, y, psi, v, u

    cdef void _set(self, tuple values) except *


cdef class Command(Record):
    cdef readonly double u, hold
    cdef readonly object mode
    cdef readonly bint commit, avoiding
    cdef readonly long threat

    cdef void _set(self, tuple values) except *
