# The C standard library headers that ripna_events cimports.
