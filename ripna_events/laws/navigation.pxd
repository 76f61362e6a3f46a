# C declarations of navigation.py, for the compiled laws that cimport it (ripna); see
# docs/design.md, "The compiled core".

from ripna_events.laws.base cimport Command, Own


cpdef Command navigate(Own own, object dest, object params)
cpdef Command _tail(double err, double omega, object params)
