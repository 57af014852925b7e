"""Read and write device descriptions as TOML files.

A device file describes either the lumped-mass chain of eq. (25)
(:class:`~hapticlib.model.device.Device`) or a measured response
(:class:`~hapticlib.model.measured.MeasuredDevice`, below). A chain, in SI units::

    name = "HBFD"                       # optional
    sample_time = 0.001                 # s
    masses = [0.2, 2.3, 2.0, 0.5]       # kg, from the handle to the actuator
    stiffness = [130e3, 84e3, 874e3]    # N/m, between neighbouring masses
    damping_ratio = 0.1                 # eq. (28) ... or `damping = [b1, b2, b3]` in N·s/m,
                                        #   not both
    ground_damping = 5.0                # N·s/m at the actuator mass
    load_cell = 1                       # optional: the element (1 to n - 1) that carries the
                                        #   force sensor

``stiffness`` and ``damping`` hold ``len(masses) - 1`` values (empty lists for a one-mass
device). Exactly one of ``damping_ratio`` (the element dampers follow eq. (28)) and
``damping`` (explicit element dampers) must be given.

**How the device closes the loop** (optional, any device file): the velocity its coupling's
damper (its PD loop's ``k_d``) uses and its actuator's electrical lag, which the designs and
checks of the command line then use by default (``--velocity`` and ``--actuator-lag``
override them)::

    actuator_lag = 0.0005               # s: a first-order lag between the held command and
                                        #   the actuator's force (amplifier, motor)
    [velocity]
    filter = "lowpass"                  # difference | lowpass | butterworth | average
    cutoff_hz = 50.0                    # Hz (lowpass, butterworth) ... or samples = 4 (average)

:func:`read_device_file` returns them with the device (:class:`DeviceFile`);
:func:`load_device` the device alone.

A measured device holds only ``name`` (optional), ``sample_time``, ``response`` (the path of a
response CSV, relative to the device file, read by
:func:`hapticlib.io.responsefile.read_response`) and ``accuracy`` (optional, relative)::

    sample_time = 0.001
    response = "hbfd_response.csv"
    accuracy = 0.01

The keys of the file are the fields of :class:`~hapticlib.model.device.Device`, which checks
the values (with :mod:`hapticlib._checks`); this module checks only what is particular to the
file (its keys, and the choice between the two damping keys). Every problem -- a missing,
unreadable, oversized or malformed file, a FIFO or device instead of a file, an unknown or
missing key, a wrong type or list length, a value out of range, NaN or infinity -- raises a
:class:`ValueError` (a :class:`TypeError` for a value of the wrong type) whose message starts
with the file, names the key, the value got and what was expected, e.g.
``hbfd.toml: masses[2] must be positive (kg), got -0.5``.

Examples
--------
>>> from hapticlib.io.devicefile import parse_device, device_to_toml
>>> d = parse_device('''
... sample_time = 0.001
... masses = [1.0]
... stiffness = []
... damping = []
... ground_damping = 2.0
... ''')
>>> d.n, d.ground_damping
(1, 2.0)
>>> parse_device(device_to_toml(d)) == d
True
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

from .. import _checks
from ..design.velocity import DIFFERENCE, KINDS, VelocityFilter
from ..errors import InputError, InputTypeError
from ..model.device import Device

# The range of a sample_time, s (every device kind checks it), where a device file's reader
# looks for it too.
from ..model.kinds import MAX_SAMPLE_TIME, MIN_SAMPLE_TIME
from .files import read_text_file, toml_mapping

__all__ = [
    "load_device",
    "parse_device",
    "device_to_toml",
    "ALLOWED_KEYS",
    "DeviceFile",
    "read_device_file",
    "parse_device_file",
    "velocity_table",
    "VELOCITY_KEYS",
]

#: Every key a device file may hold, with its unit (for the error messages).
_UNITS = {
    "name": "a string",
    "sample_time": "s",
    "masses": "kg",
    "stiffness": "N/m",
    "damping_ratio": "dimensionless, eq. (28)",
    "damping": "N·s/m",
    "ground_damping": "N·s/m",
    "response": "the path of a response CSV, relative to the device file",
    "accuracy": "relative, a bound on the error of each entry of the response",
    "load_cell": "the element of the chain (1 to n - 1) that carries the force sensor",
    "velocity": "a table: the velocity the coupling's damper uses (filter, cutoff_hz or samples)",
    "actuator_lag": "s, a first-order electrical lag of the actuator",
}
ALLOWED_KEYS = tuple(sorted(_UNITS))
_REQUIRED = ("sample_time", "masses", "stiffness", "ground_damping")
#: The keys of how the loop is closed, which any device file may hold.
_LOOP_KEYS = ("velocity", "actuator_lag")
#: The keys of a device file that points to a measured response instead of describing a chain.
_RESPONSE_KEYS = ("name", "sample_time", "response", "accuracy") + _LOOP_KEYS
#: The keys of a ``[velocity]`` table, with what each holds.
VELOCITY_KEYS = {
    "filter": "difference | lowpass | butterworth | average",
    "cutoff_hz": "Hz (lowpass, butterworth)",
    "samples": "an integer (average)",
}


def velocity_table(value) -> VelocityFilter:
    """A ``[velocity]`` table (:data:`VELOCITY_KEYS`) as a
    :class:`~hapticlib.design.velocity.VelocityFilter`; errors name the key as
    ``velocity.KEY``."""
    if not isinstance(value, Mapping):
        raise InputTypeError(f"velocity must be a table, got {value!r}")
    _checks.unknown_keys(value, VELOCITY_KEYS, where="in [velocity]", prefix="velocity.")
    if "filter" not in value:
        raise InputError(
            f"missing required key 'velocity.filter' in [velocity] ({VELOCITY_KEYS['filter']})"
        )
    with _checks.located("", "velocity."):
        kind = _checks.choice("filter", value["filter"], KINDS)
        return VelocityFilter(kind, cutoff_hz=value.get("cutoff_hz"), samples=value.get("samples"))


@dataclass(frozen=True)
class DeviceFile:
    """What a device file describes: the device, and how it closes the loop.

    Attributes
    ----------
    device : Device or MeasuredDevice
    velocity : VelocityFilter
        The velocity the coupling's damper uses (the first difference unless the file has a
        ``[velocity]`` table).
    actuator_lag : float
        s, the actuator's electrical lag (0 unless the file says).
    """

    device: object
    velocity: VelocityFilter = DIFFERENCE
    actuator_lag: float = 0.0


def _loop_settings(data, device):
    """The ``[velocity]`` table and ``actuator_lag`` of a parsed file, checked against the
    device's sample time."""
    from ..verify.plant import lag_seconds

    velocity = velocity_table(data["velocity"]) if "velocity" in data else DIFFERENCE
    with _checks.located("", "velocity."):
        velocity.coefficients(device.sample_time)  # a cut-off below Nyquist, for a Butterworth
    lag = lag_seconds(data.get("actuator_lag", 0.0))
    return velocity, lag


def load_device(path):
    """Load a device from a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The device file (format: see the module docstring).

    Returns
    -------
    Device or MeasuredDevice
        The validated device (see :func:`parse_device`).

    Raises
    ------
    ValueError
        If the file is missing, not a regular file, too large, unreadable, not UTF-8, not
        valid TOML, or its contents do not describe a valid device. The message starts with
        the path.
    TypeError
        If a value has the wrong type (a string for a number, say); the message starts with
        the path.
    """
    return read_device_file(path).device


def read_device_file(path) -> DeviceFile:
    """Load a device file: the device and how it closes the loop (:class:`DeviceFile`; errors as
    :func:`load_device`)."""
    source = _checks.path("the device file", path)
    text = read_text_file(source, "device file")
    return parse_device_file(text, source=source, base_dir=os.path.dirname(os.path.abspath(source)))


def parse_device_file(text_or_dict, source: str = "<string>", base_dir=None) -> DeviceFile:
    """:func:`parse_device`, and the file's ``[velocity]`` table and ``actuator_lag``, as a
    :class:`DeviceFile`."""
    data = toml_mapping(text_or_dict, source, "parse_device")
    device = parse_device(data, source=source, base_dir=base_dir)
    with _checks.located(source):
        velocity, lag = _loop_settings(data, device)
    return DeviceFile(device, velocity, lag)


def parse_device(text_or_dict, source: str = "<string>", base_dir=None):
    """Build a device from TOML text or from an already-parsed mapping.

    Parameters
    ----------
    text_or_dict : str or Mapping
        TOML text, or the dict :func:`tomllib.loads` would return for it.
    source : str, optional
        Name of the origin (a file name), used at the start of every error message.
    base_dir : str or os.PathLike, optional
        The folder a ``response`` path is relative to (default: the working directory).

    Returns
    -------
    Device or MeasuredDevice
        The validated device. With ``damping_ratio`` it is built by
        :meth:`Device.from_damping_ratio`, with ``damping`` directly; a file with ``response``
        (and only ``name`` and ``sample_time`` besides) gives a
        :class:`~hapticlib.model.measured.MeasuredDevice` read by
        :func:`hapticlib.io.responsefile.read_response`.

    Raises
    ------
    ValueError
        If the TOML is malformed or does not describe a valid device.
    TypeError
        If ``text_or_dict`` is neither a string nor a mapping.
    """
    data = toml_mapping(text_or_dict, source, "parse_device")
    with _checks.located(source):
        _checks.unknown_keys(data, _UNITS)
        if "response" in data or "accuracy" in data:
            if "response" not in data:
                raise InputError(
                    "'accuracy' belongs to a measured response: give 'response' too, or leave it "
                    "out"
                )
            return _measured(data, source, base_dir)
        for key in _REQUIRED:
            if key not in data:
                raise InputError(f"missing required key {key!r} ({_UNITS[key]})")
        has_ratio, has_damping = "damping_ratio" in data, "damping" in data
        if has_ratio and has_damping:
            raise InputError(
                f"give either 'damping_ratio' or 'damping', not both (got damping_ratio = "
                f"{data['damping_ratio']!r} and damping = {data['damping']!r})"
            )
        if not (has_ratio or has_damping):
            raise InputError(
                "missing damping: give 'damping_ratio' (eq. (28)) or 'damping' "
                "(len(masses) - 1 values in N·s/m)"
            )
        name = _checks.text("name", data.get("name", "device"))
        _check_sample_time(data["sample_time"])
        if "velocity" in data:
            velocity_table(data["velocity"])  # its errors before the chain's
        fields = dict(
            masses=data["masses"],
            stiffness=data["stiffness"],
            ground_damping=data["ground_damping"],
            sample_time=data["sample_time"],
            name=name,
            load_cell=data.get("load_cell", 1),
        )
        if has_ratio:
            return Device.from_damping_ratio(damping_ratio=data["damping_ratio"], **fields)
        return Device(damping=data["damping"], **fields)


def _check_sample_time(value) -> None:
    T = _checks.number("sample_time", value, "s", positive=True)
    if T < MIN_SAMPLE_TIME:
        raise InputError(
            f"sample_time must be at least {MIN_SAMPLE_TIME:g} s (a loop of at most 1 MHz; below "
            f"that the discrete model loses its digits), got {value!r}"
        )
    if T > MAX_SAMPLE_TIME:
        raise InputError(
            f"sample_time must be in seconds, at most {MAX_SAMPLE_TIME:g} s (a haptic loop runs at "
            f"10 Hz or faster), got {value!r}: for {value!r} ms write {T / 1e3:g}"
        )


def _measured(data, source, base_dir):
    from .responsefile import read_response

    others = sorted(k for k in data if k not in _RESPONSE_KEYS)
    if others:
        raise InputError(
            "a device file with 'response' holds only "
            f"{', '.join(repr(k) for k in _RESPONSE_KEYS)}; got also "
            f"{', '.join(repr(k) for k in others)} (a chain's keys describe a model, the response "
            "replaces it)"
        )
    if "sample_time" not in data:
        raise InputError("missing required key 'sample_time' (s)")
    T = _checks.number("sample_time", data["sample_time"], "s", positive=True)
    _check_sample_time(T)
    rel = _checks.text("response", data["response"], "the path of a response CSV")
    if rel == "":
        raise InputError("response must be the path of a response CSV, got ''")
    path = os.path.join(os.fspath(base_dir) if base_dir is not None else os.getcwd(), rel)
    name = _checks.label("name", data.get("name", "measured device"))
    acc = data.get("accuracy")
    if acc is not None:
        acc = _checks.number("accuracy", acc, "relative", positive=True)
    return read_response(path, T, name, source=f"response = {rel!r}: {path}", accuracy=acc)


def _toml_string(s: str) -> str:
    """``s`` as a TOML basic string (quotes, backslashes and control characters escaped)."""
    escapes = {
        '"': '\\"',
        "\\": "\\\\",
        "\b": "\\b",
        "\t": "\\t",
        "\n": "\\n",
        "\f": "\\f",
        "\r": "\\r",
    }
    out = []
    for ch in s:
        if ch in escapes:
            out.append(escapes[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_list(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def device_to_toml(device: Device, velocity=None, actuator_lag: float = 0.0) -> str:
    """Write a device as the TOML text of a device file.

    The element dampers are written explicitly (``damping = [...]``) and every float with
    :func:`repr`, so ``parse_device(device_to_toml(d)) == d`` holds exactly.

    Parameters
    ----------
    device : Device
        The device to write.
    velocity : VelocityFilter or str, optional
        The velocity its damper uses, written as a ``[velocity]`` table unless it is the first
        difference.
    actuator_lag : float
        s, written unless 0.

    Returns
    -------
    str
        TOML text (ends with a newline).
    """
    from ..design.velocity import velocity_filter

    _checks.instance(
        "device",
        device,
        Device,
        "Device (a chain of masses: a measured response or a state-space model has no device "
        "file of this form)",
    )
    vf = velocity_filter(velocity)
    loop = []
    if actuator_lag:
        loop.append(f"actuator_lag = {float(actuator_lag)!r}  # s")
    if vf.kind != "difference":
        loop += ["", "[velocity]", f"filter = {_toml_string(vf.kind)}"]
        loop.append(
            f"samples = {vf.samples}"
            if vf.kind == "average"
            else f"cutoff_hz = {float(vf.cutoff_hz)!r}  # Hz"
        )
    return "\n".join(
        [
            f"name = {_toml_string(device.name)}",
            f"sample_time = {float(device.sample_time)!r}  # s",
            f"masses = {_toml_list(device.masses)}  # kg, handle ... actuator",
            f"stiffness = {_toml_list(device.stiffness)}  # N/m",
            f"damping = {_toml_list(device.damping)}  # N·s/m",
            f"ground_damping = {float(device.ground_damping)!r}  # N·s/m",
            f"load_cell = {int(device.load_cell)}  # the element carrying the force sensor",
            *loop,
            "",
        ]
    )
