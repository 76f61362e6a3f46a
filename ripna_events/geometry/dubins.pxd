# C declarations of dubins.py, for the compiled modules that cimport it (laws.navigation);
# see docs/design.md, "The compiled core".

cpdef plan(double x, double y, double psi, double v, double r, double dx, double dy,
           double eps=*, double straight_tol=*)
