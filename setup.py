"""Build of the compiled core: the engine's hot modules, compiled by Cython where possible.

Everything else about the package is in pyproject.toml. The modules listed in
``ripna_events/core.py`` are plain Python with Cython type annotations (pure-Python
mode). ``pip install .`` compiles them with the machine's C compiler; where that fails
(no compiler, no Python headers), the install goes on without them and the same modules
run as plain Python, with the same results bit for bit (docs/design.md, "The compiled
core").

``RIPNA_EVENTS_PURE=1 pip install -e .`` skips compiling: for working on these modules,
where a compiled copy next to the source would shadow every edit.

pip shows nothing of a build that succeeds, not even its warnings (with ``-q`` or
without; only ``-v`` does), so a plain-Python install cannot announce itself here: the
package says so at run time instead (``ripna_events.compiled().reason``, and one line
on the command line's stderr). ``RIPNA_EVENTS_REQUIRE_COMPILED=1 pip install .`` makes
a core that cannot be compiled fail the install, with the reason, which pip does show.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


def _core() -> ModuleType:
    """Load ripna_events/core.py, which lists the compiled modules.

    It is loaded on its own: the package's dependencies need not be installed yet.
    """
    spec = importlib.util.spec_from_file_location(
        "_ripna_events_core", Path(__file__).parent / "ripna_events" / "core.py")
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


CORE = _core()

# no fused multiply-add: the compiled arithmetic rounds exactly as the interpreter's.
# -O1: as fast here as -O2 (the time goes to calls between Python objects), and compiles
# in two thirds of the time
FLAGS = [] if sys.platform == "win32" else ["-O1", "-g0", "-ffp-contract=off"]
REQUIRE = os.environ.get("RIPNA_EVENTS_REQUIRE_COMPILED", "") not in ("", "0")


def _plain(reason: str) -> str:
    """Return the warning for a plain-Python build; stop the build if one is refused."""
    if REQUIRE:
        raise SystemExit(f"ripna_events: {reason}, and RIPNA_EVENTS_REQUIRE_COMPILED is set")
    return f"{reason}; the package runs as plain Python"


class OptionalBuildExt(build_ext):
    """build_ext that compiles in parallel and falls back to plain Python on failure.

    All or none: the compiled modules call each other, and the shared utility module, at
    C level, so one module that fails to compile leaves the whole core plain Python.
    """

    failed: list[str]

    def finalize_options(self) -> None:
        """Compile on every core unless told how many jobs to run."""
        super().finalize_options()
        if self.parallel is None:
            self.parallel = os.cpu_count() or 1
        self.failed = []

    def run(self) -> None:
        """Build the extensions; without a compiler, warn and leave plain Python."""
        try:
            super().run()
        except Exception as exc:  # no compiler at all: plain Python
            self.warn(_plain(f"compiled core not built ({exc})"))

    def build_extension(self, ext: Extension) -> None:
        """Build one extension; if it fails, warn and note it."""
        try:
            super().build_extension(ext)
        except Exception as exc:
            self.warn(f"{ext.name} not compiled ({exc})")
            self.failed.append(ext.name)

    def build_extensions(self) -> None:
        """Build every extension; if any failed, remove the others' builds too.

        The largest C sources go first: the parallel jobs take the extensions in order,
        and starting the long compiles early keeps the jobs evenly loaded to the end.
        """
        self.extensions.sort(key=lambda ext: -sum(map(os.path.getsize, ext.sources)))
        super().build_extensions()
        if self.failed:
            for ext in self.extensions:
                Path(self.get_ext_fullpath(ext.name)).unlink(missing_ok=True)
            self.warn(_plain(f"compiled core not built ({', '.join(self.failed)} failed)"))

    def copy_extensions_to_source(self) -> None:
        """Copy the built core next to its sources (editable installs), if it was built."""
        if not self.failed:
            super().copy_extensions_to_source()


def extensions() -> list[Extension]:
    """Return the compiled modules, or none when asked for a plain-Python build."""
    if os.environ.get("RIPNA_EVENTS_PURE", "") not in ("", "0"):
        return []
    try:
        from Cython.Build import cythonize
    except ImportError:
        _plain("Cython is not installed, so the compiled core is not built")
        return []
    modules = [Extension(name, [name.replace(".", "/") + ".py"], extra_compile_args=FLAGS)
               for name in CORE.COMPILED]
    typed = [ext for ext in modules if ext.name not in CORE.UNTYPED]
    untyped = [ext for ext in modules if ext.name in CORE.UNTYPED]
    # Cython's utility code (argument parsing, type checks, ...) compiled once, in this
    # module, instead of once in every module
    shared = Extension(CORE.SHARED, [CORE.SHARED.replace(".", "/") + ".c"],
                       extra_compile_args=FLAGS)
    # no pickling support for the core's cdef classes: the engine's state never crosses
    # processes (a run's inputs and results do, and they are plain Python)
    options = {"language_level": 3, "quiet": True, "nthreads": os.cpu_count() or 1,
               "shared_utility_qualified_name": CORE.SHARED}
    return (cythonize([*typed, shared], **options,
                      compiler_directives={"infer_types": True, "auto_pickle": False})
            + cythonize(untyped, **options,
                        compiler_directives={"annotation_typing": False,
                                             "auto_pickle": False}))


setup(ext_modules=extensions(), cmdclass={"build_ext": OptionalBuildExt})
