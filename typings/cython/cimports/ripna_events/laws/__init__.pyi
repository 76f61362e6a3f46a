# ``from cython.cimports.X import name``: the C-level view of module X. It names the same
# functions and classes as ``from X import name``, so these stubs re-export X's.
