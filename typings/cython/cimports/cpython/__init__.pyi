# The CPython C-API headers that ripna_events cimports (compiled code only: they are
# never called interpreted).
