"""Faults of the world outside the arguments: a full disk, a closed pipe, a locked path.

Every program of the package (the command line, the analysis scripts) runs its body
through :func:`guarded`, which turns an ``OSError`` on any output (no space left, a
broken pipe, permission denied, a read-only file system) into one line on stderr and
exit code 1, and a closed stdout into a quiet exit, the way Unix tools end when the
reader of their output has gone (``... | head``). Runs already written to a sweep file
were flushed and fsynced one by one (:mod:`ripna_events.app.store`), so they stay.
"""

from __future__ import annotations

import errno
import os
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["CLOSED_PIPE", "OutputError", "guarded", "reason", "write_stdout", "writing"]

CLOSED_PIPE = 128 + int(getattr(signal, "SIGPIPE", 13))
"""Exit code after the reader of stdout went away (a shell's code for death by SIGPIPE)."""


class OutputError(Exception):
    """An output that could not be written; the message names it and says why."""


def reason(exc: OSError) -> str:
    """Return the system's words for ``exc`` ("No space left on device").

    >>> reason(OSError(28, "No space left on device"))
    'No space left on device'
    """
    return exc.strerror or str(exc) or type(exc).__name__


@contextmanager
def writing(path: str | Path) -> Iterator[None]:
    """Turn an OSError raised in the block into an :class:`OutputError` naming ``path``.

    >>> with writing("/nowhere/x.csv"):
    ...     open("/nowhere/x.csv", "w")
    Traceback (most recent call last):
    ...
    ripna_events.app.faults.OutputError: cannot write /nowhere/x.csv: No such file or directory
    """
    try:
        yield
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {reason(exc)}") from None


class _StdoutClosed(Exception):
    """The reader of stdout has gone (EPIPE on stdout)."""


def write_stdout(text: str) -> None:
    """Write ``text`` and a newline to stdout and flush it.

    A closed pipe becomes a quiet exit in :func:`guarded`; any other OSError an
    :class:`OutputError` naming stdout.
    """
    try:
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
    except BrokenPipeError:
        raise _StdoutClosed from None
    except OSError as exc:
        if exc.errno == errno.EPIPE:
            raise _StdoutClosed from None
        raise OutputError(f"cannot write stdout: {reason(exc)}") from None


def _silence_stdout() -> None:
    """Point stdout at the null device, so that the flush at exit cannot fail again."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError, AttributeError):
        pass


def _say(prog: str, message: str) -> None:
    try:
        sys.stderr.write(f"{prog}: {message}\n")
        sys.stderr.flush()
    except OSError:  # stderr itself is gone: the exit code is all that is left
        pass


def guarded(prog: str, body: Callable[[], int]) -> int:
    """Run ``body`` and return its exit code, with every output fault made one line.

    An :class:`OutputError`, or an OSError that reached this far, is one line on stderr
    (``prog: output failed: ...``) and exit code 1; a closed stdout is no line and exit
    code :data:`CLOSED_PIPE`. stdout is flushed here, inside the guard, so that nothing
    is left for the interpreter to fail on at exit.
    """
    try:
        code = body()
        try:
            sys.stdout.flush()
        except BrokenPipeError:
            raise _StdoutClosed from None
        except OSError as exc:
            raise OutputError(f"cannot write stdout: {reason(exc)}") from None
        return code
    except (_StdoutClosed, BrokenPipeError):  # a reader that went away, as SIGPIPE would
        _silence_stdout()
        return CLOSED_PIPE
    except OutputError as exc:
        _say(prog, f"output failed: {exc}")
        return 1
    except OSError as exc:
        where = f" {exc.filename}" if exc.filename else ""
        _say(prog, f"output failed:{where} {reason(exc)}")
        return 1
