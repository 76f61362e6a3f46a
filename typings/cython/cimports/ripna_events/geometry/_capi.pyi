# ripna_events/geometry/_capi.pxd: C-API declarations, compiled code only.

from typing import TypeVar

_T = TypeVar("_T")

def tuple_alloc(cls: type[_T], n: int, /) -> _T: ...  # an instance with n empty items
