# C declarations of queue.py, for the compiled event engine that cimports EventQueue; see
# docs/design.md, "The compiled core".

cdef class EventQueue:
    cdef list _heap
    cdef long _seq

    cpdef push(self, object t, object kind, long a, long b=*, long version=*)
    cpdef pop(self)
    cpdef peek(self)
