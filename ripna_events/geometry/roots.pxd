# C declarations of roots.py, for the compiler and for the compiled modules that cimport
# it (approach, conflict); see docs/design.md, "The compiled core".

cdef class Smooth:
    cdef public double slope
    cpdef double value(self, double t)
    cpdef double bound2(self, double m, double w)

cdef double _newton_bracketed(Smooth fn, double lo, double hi, double flo, double fhi,
                              double tol)
cdef list _isolate(Smooth fn, double a, double b, double tol, double ftol, list flats)
