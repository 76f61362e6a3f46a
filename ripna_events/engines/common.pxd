# C declarations of common.py, for the compiled event engine that cimports Craft; see
# docs/design.md, "The compiled core".

cdef class Craft:
    cdef public long ident
    cdef public double v, r_min, committed_until
    cdef public object dest, seg, seg_t0, rng


from ripna_events.laws.base cimport Command, Own


cpdef Command ask_law(object law, Own own, object dest, object observations, object params)
cpdef tuple decide(object law, Craft ac, double t, double x, double y, double psi,
                   object truth, object params)
