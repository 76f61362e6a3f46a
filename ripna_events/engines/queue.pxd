# C declarations of queue.py, for the compiled event engine that cimports EventQueue; see
# docs/design.md, "The compiled core".

cdef class EventQueue:
    cdef list _heap
    cdef long _seq
    cdef Py_ssize_t _n, _cap
    cdef double* _t
    cdef long* _kind
    cdef long* _a
    cdef long* _b
    cdef long* _sq
    cdef long* _ver

    cpdef push(self, double t, object kind, long a, long b=*, long version=*)
    cpdef pop(self)
    cdef (double, long, long, long, long, long) pop_fields(self) except *
    cpdef peek(self)
    cdef void _grow(self) except *
    cdef void _remove_root(self)
    cdef bint _less(self, double t, long kind, long a, long b, long sq, Py_ssize_t j)
    cdef bint _earlier(self, Py_ssize_t i, Py_ssize_t j)
    cdef void _move(self, Py_ssize_t src, Py_ssize_t dst)
    cdef void _set(self, Py_ssize_t i, double t, long kind, long a, long b, long sq, long ver)
    cdef object _event(self, Py_ssize_t i)
