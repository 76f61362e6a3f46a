# C declarations of approach.py, for the compiled event engine that cimports them; see
# docs/design.md, "The compiled core".

from ripna_events.geometry.relative cimport Relative
from ripna_events.geometry.segments cimport Track


cpdef list crossings_of(Relative rel, double radius, double t_lo, double t_hi, double tol)
cpdef object arrival(Track track, object seg, double dest_x, double dest_y, double capture,
                     double t_lo, double t_hi, double tol)
cdef object _min_separation(Relative rel, double t_lo, double t_hi, double tol)
