"""A mypy plugin for the C arrays of Cython's pure-Python mode.

``s: cython.double[256]`` declares a C array of 256 doubles in a compiled module. No stub
can say that (a size is not a type argument), so this plugin reads the annotation: an array
of a C numeric type is a list of its Python type, which is what the interpreted code puts
in its place. Without a size, the names mean what ``cython/__init__.pyi`` says.
"""

from __future__ import annotations

from collections.abc import Callable

from mypy.plugin import AnalyzeTypeContext, Plugin
from mypy.types import RawExpressionType, Type

# the C types that have arrays in ripna_events, and the Python type of their values
_SCALARS = {
    "cython.double": "builtins.float",
    "cython.int": "builtins.int",
    "cython.long": "builtins.int",
}


def _analyze(python_type: str) -> Callable[[AnalyzeTypeContext], Type]:
    def analyze(ctx: AnalyzeTypeContext) -> Type:
        scalar = ctx.api.named_type(python_type, [])
        args = ctx.type.args
        if not args:
            return scalar
        size = args[0]
        if (len(args) != 1 or not isinstance(size, RawExpressionType)
                or not isinstance(size.literal_value, int) or size.literal_value <= 0):
            ctx.api.fail("a C array type takes one positive integer size", ctx.context)
        return ctx.api.named_type("builtins.list", [scalar])

    return analyze


class CythonArrays(Plugin):
    """Types an annotation ``cython.double[n]`` (and int, long) as a list of its values."""

    def get_type_analyze_hook(self, fullname: str) -> Callable[[AnalyzeTypeContext], Type] | None:
        """Return the hook that types the C scalar ``fullname`` and its arrays, else None."""
        python_type = _SCALARS.get(fullname)
        return _analyze(python_type) if python_type else None


def plugin(version: str) -> type[Plugin]:
    """Return the plugin class; mypy calls this entry point with its own version."""
    return CythonArrays
