# ripna_events/geometry/_capi.pxd: C-API declarations, compiled code only.

from typing import TypeVar

_T = TypeVar("_T")

def tuple_alloc(cls: type[_T], n: int, /) -> _T: ...  # an instance with n empty items
def is_tuple_type(cls: object, /) -> bool: ...  # whether cls is tuple or a subclass of it
