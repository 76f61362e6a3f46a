# Type stubs for the part of Cython's pure-Python mode that ripna_events uses.
#
# The ``cython`` module ships no stubs. Interpreted, it is a shadow whose decorators do
# nothing and whose C types stand for Python values; compiled, the same names are read by
# the compiler. These stubs describe the interpreted meaning, which is also what the
# compiled code computes: the decorators return what they decorate, a C numeric type is the
# Python type its values convert to, a pointer is indexed like a sequence. C arrays
# (``s: cython.double[256]``) are beyond a stub: the mypy plugin ../cython_arrays.py reads them.

import builtins
from collections.abc import Callable
from typing import Any, Generic, TypeAlias, TypeVar, overload

# ``cython.final`` is typing.final: a final class cannot be subclassed nor a final method
# overridden, compiled or not.
from typing import final as final

_T = TypeVar("_T")
_V = TypeVar("_V")
_F = TypeVar("_F", bound=Callable[..., Any])
_C = TypeVar("_C", bound=type)

compiled: bool  # whether the module that asks is running compiled

# C scalar types, as the Python types their values convert to
double: TypeAlias = builtins.float
int: TypeAlias = builtins.int
long: TypeAlias = builtins.int
size_t: TypeAlias = builtins.int
ulonglong: TypeAlias = builtins.int
Py_ssize_t: TypeAlias = builtins.int
bint: TypeAlias = builtins.bool
void: TypeAlias = None

# C pointers (compiled code only). Any data pointer converts to void*, as in C.
class p_void:
    def __bool__(self) -> builtins.bool: ...

class p_double(p_void):
    def __getitem__(self, i: builtins.int, /) -> builtins.float: ...
    def __setitem__(self, i: builtins.int, value: builtins.float, /) -> None: ...

class p_long(p_void):
    def __getitem__(self, i: builtins.int, /) -> builtins.int: ...
    def __setitem__(self, i: builtins.int, value: builtins.int, /) -> None: ...

# ``cython.pointer[T]``, a T*: indexed like a sequence (p[0] is the T it points to) and
# moved by adding an offset
class pointer(p_void, Generic[_T]):
    def __getitem__(self, i: builtins.int, /) -> _T: ...
    def __setitem__(self, i: builtins.int, value: _T, /) -> None: ...
    def __add__(self, i: builtins.int, /) -> pointer[_T]: ...

# decorators: each returns what it decorates
def cfunc(f: _F, /) -> _F: ...
def ccall(f: _F, /) -> _F: ...
def inline(f: _F, /) -> _F: ...
def cclass(cls: _C, /) -> _C: ...
def locals(**types: object) -> Callable[[_F], _F]: ...  # C types of locals, by name
def cdivision(on: builtins.bool, /) -> Callable[[_F], _F]: ...  # C's division, unchecked
def exceptval(*, check: builtins.bool) -> Callable[[_F], _F]: ...  # whether C callers check

@overload
def declare(t: type[_T], /) -> _T: ...
@overload
def declare(t: type[object], value: _V, /) -> _V: ...  # interpreted, the value itself
def cast(t: type[_T], value: object, /) -> _T: ...
def sizeof(t: object, /) -> builtins.int: ...
def address(value: _T, /) -> pointer[_T]: ...  # &value (compiled code only)
