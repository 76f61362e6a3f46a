# C declarations of conflict.py, for the compiled event engine that cimports them; see
# docs/design.md, "The compiled core".

from ripna_events.geometry.relative cimport Relative
from ripna_events.geometry.views cimport Search, View


cdef object _first_conflict(Relative rel, View view, Search search, double t_lo,
                            double t_hi)
cpdef long tick_index(double t0, double tau, double t)
