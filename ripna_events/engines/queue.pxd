# C declarations of queue.py, for the compiled event engine that cimports EventQueue; see
# docs/design.md, "The compiled core".

# one entry of the compiled heap: the key (t, kind, a, b, sq) and the owner's version
cdef struct Entry:
    double t
    long kind
    long a
    long b
    long sq
    long ver


cdef class EventQueue:
    cdef list _heap
    cdef long _seq
    cdef Py_ssize_t _n, _cap
    cdef Entry* _e

    cpdef push(self, double t, object kind, long a, long b=*, long version=*)
    cpdef pop(self)
    cdef (double, long, long, long, long, long) pop_fields(self) except *
    cpdef peek(self)
    cdef void _grow(self) except *
    cdef void _remove_root(self)
    cdef object _event(self, Py_ssize_t i)


cdef bint _before(Entry* x, Entry* y) noexcept
