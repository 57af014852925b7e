"""Writing to the standard streams safely: a closed reader (``| head``), a full disk
(``> /dev/full``), a control character in a message (an escape sequence in a path), an inf in a
JSON object.

Plain Python, no numpy (as :mod:`hapticlib.io.signals`): the command line writes its ``--help``
and ``--version`` through these, and those must not pay for numpy (``tests/test_startup.py``).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys

__all__ = ["finite", "emit", "discard", "stream_error", "os_message", "printable_lines", "one_line"]


def finite(v):
    """JSON has no inf or nan: such values are written as null (also inside nested objects)."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [finite(x) for x in v]
    return v


def emit(stream, text: str) -> None:
    """Print to a stream that may be closed (``| head``) or full (``> /dev/full``) without a
    traceback: a reader that went away (:class:`BrokenPipeError`) is nothing more to say and no
    one to say it to; any other failure to write is raised again as an :class:`OSError` that
    names the stream (``standard output``), after the stream is pointed at ``/dev/null`` so that
    the interpreter's own flush at exit does not fail again."""
    try:
        print(text, file=stream, flush=True)
    except OSError as exc:
        discard(stream)
        if isinstance(exc, BrokenPipeError):
            return
        raise stream_error(stream, exc) from None


def discard(stream) -> None:
    """Point ``stream``'s file descriptor at ``/dev/null`` and drop what its buffer holds."""
    with contextlib.suppress(OSError, ValueError, AttributeError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), stream.fileno())
    with contextlib.suppress(OSError, ValueError, AttributeError):
        stream.flush()  # the buffered rest goes to /dev/null now


def stream_error(stream, exc: OSError) -> OSError:
    """The failure to write ``stream``, as an :class:`OSError` whose message names it."""
    if stream is sys.stdout or stream is sys.__stdout__:
        name = "standard output"
    elif stream is sys.stderr or stream is sys.__stderr__:
        name = "standard error"
    else:
        name = {1: "standard output", 2: "standard error"}.get(_fileno(stream), "the output")
    return OSError(exc.errno, f"cannot write to {name}: {exc.strerror or exc}")


def _fileno(stream):
    try:
        return stream.fileno()
    except (OSError, ValueError, AttributeError):
        return None


def os_message(exc: OSError) -> str:
    """The system's refusal in words, with the file it concerns: ``o.csv: No space left on
    device`` rather than ``[Errno 28] No space left on device``."""
    from .._checks import printable

    text = exc.strerror or str(exc)
    if exc.filename is not None and printable(exc.filename) not in text:
        where = printable(exc.filename)
        if exc.filename2 is not None:
            where += f" -> {printable(exc.filename2)}"
        return f"{where}: {text}"
    return text


def printable_lines(text: str) -> str:
    """A text with any control character but its line breaks (an escape sequence in a path it
    echoes) written as an escape: nothing raw reaches the terminal."""
    from .._checks import printable

    return "\n".join(printable(line) for line in text.split("\n"))


def one_line(text: str) -> str:
    """``text`` on one line (its line breaks and tabs as spaces) with any other control
    character (an escape sequence from a path, a NUL) written as an escape, so that nothing raw
    reaches the terminal."""
    from .._checks import printable

    for c in "\r\n\t\x0b\x0c":
        text = text.replace(c, " ")
    return " ".join(printable(text).split())
