"""Command line: ``python -m hapticlib``.

::

    python -m hapticlib design impedance DEVICE.toml --bc 100 [--model exact|sampled|eq2]
        [--delay [N]] [--json]
    python -m hapticlib design admittance DEVICE.toml --kp 50e3 --kd 100 --ratio 50 [...]
    python -m hapticlib zwidth impedance DEVICE.toml --kc 50e3 --bc 100 [--model sampled|eq2]
        [--delay [N]] [--json]
    python -m hapticlib zwidth admittance DEVICE.toml --kp 50e3 --kd 100 --mc 8 --bc 400 [...]
    python -m hapticlib verify impedance DEVICE.toml --kc 50e3 --bc 100 [--delay [N]]
        [--delay-at ...] [--json]
    python -m hapticlib verify admittance DEVICE.toml --kp 50e3 --kd 100 --mc 31 --bc 1550 [...]
    python -m hapticlib response DEVICE.toml --out RESPONSE.csv [--model sampled|eq2] [--wmin 1]
        [--n 10000]
    python -m hapticlib map impedance DEVICE.toml --kc LO:HI:N[:log] --bc LO:HI:N --out MAP.csv
        [--png MAP.png] [--delay N ...] [--velocity FILTER ...] [--actuator-lag TAU] [--json]
    python -m hapticlib map admittance DEVICE.toml --kp 50e3 --kd 100 --mc LO:HI:N
        (--bc LO:HI:N | --ratio LO:HI:N) --out MAP.csv [...]
    python -m hapticlib simulate SCENARIO.toml --out LOG.csv [--velocity FILTER]
        [--actuator-lag TAU] [--json]
    python -m hapticlib experiments regenerate [--check] [--data DIR] [--only NAME ...]
    python -m hapticlib fidelity [--data DIR] [--json]
    python -m hapticlib observe LOG.csv [--port actuator|human] [--delay N] [--eps J] [--json]

The verbs are a table (:data:`VERBS`, :mod:`hapticlib.cli.verbs`): each reads its input, calls
the library (which owns the checks: :mod:`hapticlib.verify.checked` verifies every design it
returns) and prints the result's own ``to_dict()`` with ``--json`` (every field listed in
:mod:`hapticlib.cli.fields` and in the verb's ``--help``), its own ``summary()`` otherwise,
through :mod:`hapticlib.io.streams` (a closed or full stream, a control character). Exit status:
0 every check held, 1 one failed (unstable, not verified, no coupling; a differing log; a trial
not shown stable, a limit cycle or one nothing excited, which has no verdict), 2 bad input --
one line on stderr (a JSON object with ``--json``), never a traceback for a refused input; a
bug is a traceback. A bad input exits 2 whatever the state of the streams (with stderr on a
full disk the line is lost, the status is not); a result, ``--help`` or ``--version`` that
cannot be written to a full standard output exits 2 with one line on stderr that names it. No
option is taken by an abbreviation (``--js`` is refused, not read as ``--json``). Every control
character a message or a result would send to the terminal (an escape sequence in a path) is
written as an escape.
"""

from __future__ import annotations

import contextlib
import json
import sys
import warnings

from ..errors import HapticlibError
from ..io.streams import discard, emit, finite, one_line, os_message, printable_lines, stream_error
from .parser import UsageError, build_parser
from .verbs import VERBS

__all__ = ["main", "VERBS", "UsageError", "EXIT_OK", "EXIT_FAILED", "EXIT_USAGE"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports Ctrl-C


def main(argv=None) -> int:
    from ..io.signals import Terminated, terminating_signals  # no numpy: --help stays light

    parser = build_parser()
    args = None
    want_json = "--json" in (argv if argv is not None else sys.argv[1:])
    try:
        with terminating_signals(), warnings.catch_warnings():
            warnings.simplefilter(
                "error", RuntimeWarning
            )  # an overflow or a NaN is an error, never a warning
            args = _parse(parser, argv)
            out, text, held = VERBS[args.verb](args)
        if want_json:
            emit(sys.stdout, json.dumps(finite(out), allow_nan=False))
        else:
            emit(sys.stdout, printable_lines(text))
        return EXIT_OK if held else EXIT_FAILED
    except KeyboardInterrupt:
        return _error(
            "interrupted (nothing was written, or the previous file was kept)",
            want_json,
            EXIT_INTERRUPTED,
        )
    except Terminated as exc:
        return _error(
            f"terminated by signal {exc.signum} (nothing was written, or the previous file was "
            "kept)",
            want_json,
            128 + exc.signum,
        )
    except RuntimeWarning as exc:
        return _error(
            f"the computation overflowed or lost its numbers ({exc}){_numeric_options(args)}: use "
            "values that double precision can carry through the loop",
            want_json,
        )
    except (
        HapticlibError,
        OSError,
    ) as exc:  # a refused input, or the system's refusal; anything else is a bug
        return _error(os_message(exc) if isinstance(exc, OSError) else str(exc), want_json)


def _parse(parser, argv):
    """``parser.parse_args(argv)``; ``--help`` and ``--version`` end here (``SystemExit`` 0) once
    written, or with an :class:`OSError` naming standard output where they could not be."""
    try:
        return parser.parse_args(argv)
    except OSError as exc:
        discard(sys.stdout)
        if isinstance(exc, BrokenPipeError):  # the reader took what it wanted (``| head``)
            raise SystemExit(EXIT_OK) from None
        raise stream_error(sys.stdout, exc) from None


def _error(message: str, want_json: bool, status: int = EXIT_USAGE) -> int:
    """Say ``message`` on stderr (one line; a JSON object with ``--json``) and return ``status``,
    whether or not stderr can be written: a bad input exits 2 whatever the state of the
    streams."""
    message = one_line(message)
    with contextlib.suppress(OSError):
        emit(
            sys.stderr,
            json.dumps({"error": message, "status": status}) if want_json else f"error: {message}",
        )
    return status


def _numeric_options(args) -> str:
    """`` with --kc 1e+308 ...``: the numeric options given, for an overflow's message."""
    if args is None:
        return ""
    given = [
        f"--{k} {v:g}"
        for k, v in sorted(vars(args).items())
        if isinstance(v, float) and k not in ("wmin",) and v is not None
    ]
    return (" with " + " ".join(given)) if given else ""
