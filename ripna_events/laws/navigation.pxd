# C declarations of navigation.py, for the compiled laws that cimport it (ripna); see
# docs/design.md, "The compiled core".

cpdef object navigate(object own, object dest, object params)
cdef object _command(object u, object hold, object mode)
cpdef object _tail(object err, object omega, object params)
