# C-API declarations for the compiled core, where Cython's own lack them. There is no
# _capi module: this file only declares (docs/design.md, "The compiled core").

cdef extern from *:
    """
    /* a new instance of the tuple subclass cls with n empty items, allocated the way
       tuple.__new__ allocates one: by cls's own tp_alloc */
    #define ripna_tuple_alloc(cls, n) \
        (((PyTypeObject *)(cls))->tp_alloc((PyTypeObject *)(cls), (n)))
    /* whether cls is tuple or a subclass of it: one test of the type's flags */
    #define ripna_is_tuple_type(cls) \
        (PyType_Check(cls) && PyType_FastSubclass((PyTypeObject *)(cls), Py_TPFLAGS_TUPLE_SUBCLASS))
    /* a new, unfilled instance of the extension type cls (a segments.Record), made by
       its own tp_new without arguments, as cls.__new__(cls) makes one */
    #define ripna_new_instance(cls, no_args) \
        (((PyTypeObject *)(cls))->tp_new((PyTypeObject *)(cls), (no_args), NULL))
    /* whether cls is a subtype of the type base */
    #define ripna_is_subtype(cls, base) \
        (PyType_Check(cls) && PyType_IsSubtype((PyTypeObject *)(cls), (PyTypeObject *)(base)))
    """
    object tuple_alloc "ripna_tuple_alloc"(object cls, Py_ssize_t n)
    bint is_tuple_type "ripna_is_tuple_type"(object cls)
    object new_instance "ripna_new_instance"(object cls, tuple no_args)
    bint is_subtype "ripna_is_subtype"(object cls, object base)
