"""The command line's options: one argparse parser built from a table (:func:`_table`: each verb
and display, its help and its options), errors as one line (exit 2), the JSON fields listed
(:mod:`hapticlib.cli.fields`)."""

from __future__ import annotations

import argparse
import math
import os
import sys

from ..errors import InputError
from .fields import ABOUT, JSON_FIELDS, MAP_COLUMNS, epilog  # noqa: F401 -- JSON_FIELDS, MAP_COLUMNS here too

__all__ = ["UsageError", "build_parser", "DEFAULT_DATA", "MAX_GRID", "JSON_FIELDS"]

DEFAULT_DATA = "data"
MAX_GRID = 1_000_000  # grid points


class UsageError(InputError):
    """Bad command-line input."""


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line and exit status 2, that takes no
    abbreviation of an option (``--js`` is not ``--json``: a script that misspells an option is
    told, not given text where it asked for JSON), and whose ``--help`` and ``--version`` fail
    (:class:`OSError`, exit status 2 in :func:`hapticlib.cli.main`) where they cannot be written,
    instead of exiting 0 with nothing written."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        raise UsageError(f"{self.prog}: {message}")

    def _parse_optional(self, arg_string):
        # A value that starts as a negative number ("-inf", "-1e3", "-nan", an axis "-5:1:3") is
        # an option's value, not an option (no option starts with a digit): its type then says
        # what is expected of it, where argparse (which takes only "-1" and "-1.5" for
        # numbers) would say "expected one argument".
        if _negative_value(arg_string) and arg_string not in self._option_string_actions:
            return None
        return super()._parse_optional(arg_string)

    def _print_message(self, message, file=None):
        if message:
            file = file or sys.stderr
            file.write(message)
            file.flush()  # a full disk shows here, not at the interpreter's exit


def _negative_value(text: str) -> bool:
    """``text`` reads as a negative number, or starts as one (``-5:1:3``)."""
    if text[:1] != "-" or text[:2] == "--":
        return False
    if text[1:2].isdigit() or text[1:2] == ".":
        return True
    try:
        float(text)
    except ValueError:
        return False
    return True


def _number(name: str, unit: str, *, allow_zero: bool):
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a number ({unit}), got {text!r}"
            ) from None
        if not math.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
            what = "non-negative" if allow_zero else "positive"
            raise argparse.ArgumentTypeError(
                f"{name} must be a finite {what} number ({unit}), got {text!r}"
            )
        return x

    return parse


def _velocity(text: str):
    """``--velocity``: a :class:`~hapticlib.design.velocity.VelocityFilter` from its text."""
    from ..design.velocity import parse_velocity

    try:
        return parse_velocity(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


#: The most points one axis of a map takes.
MAX_AXIS = 1000


def _axis(name: str, unit: str):
    """A map's axis: ``LO:HI:N`` (``N`` points evenly spaced), ``LO:HI:N:log`` (geometrically)
    or one value."""

    def parse(text: str):
        import numpy as np

        parts = text.split(":")
        bad = argparse.ArgumentTypeError(
            f"{name} must be LO:HI:N (N evenly spaced values from LO to HI, {unit}), "
            f"LO:HI:N:log (geometrically spaced) or one value, got {text!r}"
        )
        if len(parts) == 1:
            parts = [parts[0], parts[0], "1"]
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3] != "log"):
            raise bad
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise bad from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo < 0 or hi < lo:
            raise argparse.ArgumentTypeError(
                f"{name} must run from LO to HI with 0 <= LO <= HI ({unit}), got {text!r}"
            )
        if not 1 <= n <= MAX_AXIS or (n == 1) != (lo == hi):
            raise argparse.ArgumentTypeError(
                f"{name}: N must be 1 to {MAX_AXIS} points (1 exactly when LO = HI), got {text!r}"
            )
        if len(parts) == 4:
            if lo <= 0:
                raise argparse.ArgumentTypeError(
                    f"{name}: a geometric axis needs LO > 0 ({unit}), got {text!r}"
                )
            return np.geomspace(lo, hi, n)
        return np.linspace(lo, hi, n)

    return parse


def _jobs(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--jobs must be a whole number of processes, got {text!r}"
        ) from None
    if not 1 <= n <= 256:
        raise argparse.ArgumentTypeError(f"--jobs must be from 1 to 256 processes, got {text!r}")
    return n


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--n must be an integer number of grid points, got {text!r}"
        ) from None
    if not 2 <= n <= MAX_GRID:
        raise argparse.ArgumentTypeError(
            f"--n must be between 2 and {MAX_GRID} grid points, got {text!r}"
        )
    return n


#: The gain options: unit, whether 0 is allowed, help.
_GAINS = {
    "kc": ("N/m", True, "coupling stiffness k_c in N/m"),
    "bc": ("N·s/m", True, "coupling damping b_c in N·s/m"),
    "kp": ("N/m", True, "PD proportional gain k_p in N/m"),
    "kd": ("N·s/m", True, "PD derivative gain k_d in N·s/m"),
    "mc": ("kg", False, "coupling mass m_c in kg"),
    "ratio": ("1/s", False, "b_c / m_c in 1/s (the paper's couplings have 50)"),
}

_VELOCITY_HELP = (
    "the velocity the coupling's damper (the PD loop's k_d on the admittance display) uses: "
    "difference (the encoder's first difference), lowpass:FC or butterworth:FC (a first- or "
    "second-order low-pass at FC Hz on it), average:N (the mean of the last N first "
    "differences); in the exact loop, the guarantee and the bound models"
)
_LAG_HELP = (
    "a first-order electrical lag of the actuator (amplifier, motor) between the held command "
    "and the force, in s; in the exact loop and the guarantee (the bound models leave it out, as "
    "they do the latency)"
)
_DEVICE = ("device", dict(metavar="DEVICE.toml", help="device file (see data/devices/hbfd.toml)"))
_JSON = ("--json", dict(action="store_true", help="print one JSON object instead of a summary"))
_DATA = (
    "--data",
    dict(
        metavar="DIR",
        default=DEFAULT_DATA,
        help="the data folder of the book (default: data/ in the current directory)",
    ),
)
_DELAY_AT = dict(choices=("actuator", "environment"), default="actuator")


def _out(metavar: str, help: str, **kw):
    return ("--out", dict(metavar=metavar, required=True, help=help, **kw))


def _loop(several: bool = False, default_from: str = "the device file's") -> list:
    """``--velocity`` and ``--actuator-lag`` (``several``: one map for each velocity)."""
    more = "; repeat for several maps on one figure)" if several else ")"
    velocity = dict(metavar="FILTER", type=_velocity, default=None)
    velocity["action"] = "append" if several else "store"
    velocity["help"] = (
        f"{_VELOCITY_HELP} (default: {default_from} [velocity], else difference{more}"
    )
    lag = dict(metavar="TAU", type=_number("--actuator-lag", "s", allow_zero=True), default=None)
    lag["help"] = f"{_LAG_HELP} (default: {default_from} actuator_lag, else 0)"
    return [("--velocity", velocity), ("--actuator-lag", lag)]


def _delay() -> list:
    """``--delay [N]`` and ``--delay-at`` of one loop."""
    return [
        (
            "--delay",
            dict(
                nargs="?",
                const=1.0,
                default=0.0,
                metavar="N",
                type=_number("--delay", "samples", allow_zero=True),
                help="latency in samples, fractional allowed (--delay alone: 1)",
            ),
        ),
        (
            "--delay-at",
            dict(
                **_DELAY_AT,
                help="where the latency sits: at the actuator (computation, amplifier; default) "
                "or between the coupling and the environment (explicit integration, a whole "
                "number of samples)",
            ),
        ),
    ]


def _grid(models=("sampled", "eq2"), default: str = "sampled") -> list:
    """``--model``, ``--wmin`` and ``--n``: the discrete model and its frequency grid."""
    return [
        (
            "--model",
            dict(
                choices=models,
                default=default,
                help=f"the model: {', '.join(models)} (default {default}); exact = the exact "
                "sampled loop, sampled = the discrete model with the exact hold, eq2 = the "
                "paper's eq. (2)",
            ),
        ),
        (
            "--wmin",
            dict(
                type=_number("--wmin", "rad/s", allow_zero=False),
                default=1.0,
                help="lowest frequency of the design grid in rad/s (default 1); the grid runs up "
                "to Nyquist pi/T",
            ),
        ),
        ("--n", dict(type=_count, default=10_000, help="number of grid points (default 10000)")),
    ]


def _gains(*names: str, series: bool = False) -> list:
    """The gains given (``series``: the admittance display's mass-damper, whose b_c is not 0)."""
    out = []
    for name in names:
        unit, zero, text = _GAINS[name]
        zero = zero and not (series and name == "bc")
        kind = _number(f"--{name}", unit, allow_zero=zero)
        out.append((f"--{name}", dict(type=kind, required=True, help=text)))
    return out


def _axes(*names: str, required: bool = True) -> list:
    """A map's axes (``LO:HI:N``): ``--kc``, ``--bc``, ``--mc``, ``--ratio``."""
    words = {"kc": "stiffnesses k_c", "bc": "dampings b_c", "mc": "masses m_c"}
    out = []
    for name in names:
        unit, _, _ = _GAINS[name]
        text = f"the coupling {words[name]}, {unit}" if name in words else None
        text = text or "the ratios b_c/m_c, 1/s (the paper's couplings have 50)"
        kw = dict(type=_axis(f"--{name}", unit), metavar="LO:HI:N", help=text)
        out.append((f"--{name}", dict(kw, required=True) if required else kw))
    return out


def _map(gains, axes) -> dict:
    """``map DISPLAY``: its options."""
    delays = dict(action="append", metavar="N", default=None)
    delays["type"] = _number("--delay", "samples", allow_zero=True)
    delays["help"] = "latency in samples, fractional allowed (default 0); repeat for several maps"
    jobs = f"processes to verify the rows in (default {_default_jobs()}: the CPUs here, at most 8)"
    return dict(
        options=[_DEVICE, _JSON, *_gains(*gains), *axes, ("--delay", delays)]
        + [("--delay-at", dict(**_DELAY_AT, help="where the latency sits (default actuator; "
                                               "environment: a whole number)"))]
        + _loop(several=True)
        + [
            _out("MAP.csv", "CSV to write (replaced atomically; not inside the book's data/ "
                 "folder)"),
            ("--png", dict(metavar="MAP.png", default=None, help="also draw the stable region's "
                           "boundary of each map, in SI units")),
            ("--jobs", dict(type=_jobs, default=_default_jobs(), help=jobs + "; the map does not "
                            "depend on it")),
        ],
    )  # fmt: skip


def _table() -> dict:
    """Every verb and display (``"design impedance"``): its options, ``(flag, argparse keywords)``
    (``(None, [options])`` for a group of which exactly one is given), or ``dest`` where it is a
    group of displays or actions. Its help and description are :data:`~.fields.ABOUT`'s, its
    epilog the JSON fields of :data:`~.fields.JSON_FIELDS` (by the verb's name, or its group's)."""
    design = [_DEVICE, _JSON, *_loop(), *_delay(), *_grid(("exact", "sampled", "eq2"), "exact")]
    one = [_DEVICE, _JSON, *_loop(), *_delay()]  # one coupling: zwidth, verify
    # the gains given, and whether the coupling is in series (its b_c not 0: a mass-damper)
    displays = {"impedance": (("kc", "bc"), False), "admittance": (("kp", "kd", "mc", "bc"), True)}
    t = {"design": dict(dest="display")}
    t["design impedance"] = dict(options=design + _gains("bc"))
    t["design admittance"] = dict(options=design + _gains("kp", "kd", "ratio"))
    for verb, grid in (("zwidth", _grid()), ("verify", [])):
        t[verb] = dict(dest="display")
        for display, (gains, series) in displays.items():
            t[f"{verb} {display}"] = dict(options=one + grid + _gains(*gains, series=series))
    t["response"] = dict(
        options=[_DEVICE, _JSON, *_grid()]
        + [_out("RESPONSE.csv", "CSV to write (replaced atomically; not the device file itself)")]
    )
    t["simulate"] = dict(
        options=[
            ("scenario", dict(metavar="SCENARIO.toml", help="scenario file (see data/scenarios/)")),
            _out("LOG.csv", "CSV log to write (replaced atomically: a failing run leaves an "
                 "existing file as it was)"),
            _JSON,
            *_loop(default_from="the scenario's"),
        ]
    )  # fmt: skip
    t["map"] = dict(dest="display")
    t["map impedance"] = _map((), _axes("kc", "bc"))
    t["map admittance"] = _map(
        ("kp", "kd"), [*_axes("mc"), (None, _axes("bc", "ratio", required=False))]
    )
    t["fidelity"] = dict(
        options=[_DATA, ("--json", dict(action="store_true", help="print one JSON object: the "
                                          "rows and the counts"))]
    )  # fmt: skip
    t["observe"] = dict(options=_observe())
    t["experiments"] = dict(dest="action")
    t["experiments regenerate"] = dict(options=_regenerate())
    return t


def _observe() -> list:
    port = "the port to observe (default: actuator where the log has it, else human)"
    eps = "energy below -eps counts as generated (default: 10⁻⁶ of the energy exchanged, at "
    delay = "for a log of commands only (F_cmd, no F_act): the actuator applied each command N "
    return [
        ("log", dict(metavar="LOG.csv", help="a time-series log with t_s and the port's columns")),
        ("--port", dict(choices=("actuator", "human"), default=None, help=port)),
        ("--eps", dict(type=_number("--eps", "J", allow_zero=True), default=None, metavar="J",
                       help=eps + "least 10⁻⁹ J)")),
        ("--delay", dict(type=_number("--delay", "samples", allow_zero=True), default=None,
                         metavar="N", help=delay + "samples late (fractional allowed); default 0, "
                         "at once")),
        _JSON,
    ]  # fmt: skip


def _regenerate() -> list:
    only = "only these experiments (hapticlib.report.experiments.EXPERIMENTS); the manifest is "
    return [
        ("--check", dict(action="store_true", help="compare instead of writing; exit 1 if any "
                         "file differs")),
        _DATA,
        ("--only", dict(metavar="NAME", nargs="+", help=only + "left alone")),
        ("--json", dict(action="store_true", help="print one JSON object")),
    ]  # fmt: skip


def _default_jobs() -> int:
    """:func:`hapticlib.verify.maps.default_jobs` (the CPUs this process may run on, at most 8),
    here without importing it: that module needs numpy, and ``--help`` must not
    (``tests/test_startup.py`` checks that the two agree)."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(8, n))


def build_parser() -> argparse.ArgumentParser:
    """The parser of :func:`_table`: a subparser for each verb and display."""
    from .. import __version__

    parser = _Parser(prog="python -m hapticlib", description=ABOUT[""][1])
    parser.add_argument("--version", action="version", version=f"hapticlib {__version__}")
    groups = {"": parser.add_subparsers(dest="verb", metavar="VERB", parser_class=_Parser)}
    groups[""].required = True
    for path, spec in _table().items():
        group, _, name = path.rpartition(" ")
        text, description = ABOUT[path]
        fields = path if path in JSON_FIELDS else group
        more = {"epilog": epilog(fields)} if fields in JSON_FIELDS and "dest" not in spec else {}
        p = groups[group].add_parser(name, help=text, description=description, **more)
        if "dest" in spec:
            dest = spec["dest"]
            groups[path] = p.add_subparsers(dest=dest, metavar=dest.upper(), parser_class=_Parser)
            groups[path].required = True
        for flag, options in spec.get("options", ()):
            if flag is None:  # a group: exactly one of them
                one = p.add_mutually_exclusive_group(required=True)
                for f, kw in options:
                    one.add_argument(f, **kw)
            else:
                p.add_argument(flag, **options)
    return parser
