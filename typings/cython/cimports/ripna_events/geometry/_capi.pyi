# ripna_events/geometry/_capi.pxd: C-API declarations, compiled code only.

from typing import TypeVar

_T = TypeVar("_T")

def tuple_alloc(cls: type[_T], n: int, /) -> _T: ...  # an instance with n empty items
def is_tuple_type(cls: object, /) -> bool: ...  # whether cls is tuple or a subclass of it
def new_instance(cls: type[_T], no_args: tuple[()], /) -> _T: ...  # cls's tp_new, unfilled
def is_subtype(cls: object, base: type, /) -> bool: ...  # whether cls is a subtype of base
