"""Read and write :class:`~hapticlib.device.Device` descriptions as TOML files.

A device file describes the lumped-mass chain of eq. (25) in SI units::

    name = "HBFD"                       # optional
    sample_time = 0.001                 # s
    masses = [0.2, 2.3, 2.0, 0.5]       # kg, from the handle to the actuator
    stiffness = [130e3, 84e3, 874e3]    # N/m, between neighbouring masses
    damping_ratio = 0.1                 # eq. (28) ... or `damping = [b1, b2, b3]` in N·s/m, not both
    ground_damping = 5.0                # N·s/m at the actuator mass

``stiffness`` and ``damping`` hold ``len(masses) - 1`` values (empty lists for a one-mass
device). Exactly one of ``damping_ratio`` (the element dampers follow eq. (28)) and
``damping`` (explicit element dampers) must be given.

The file is checked before the :class:`~hapticlib.device.Device` is built, and every
problem -- a missing, unreadable or malformed file, an unknown or missing key, a wrong
type or list length, a value out of range, NaN or infinity -- raises a :class:`ValueError`
whose message names the file, the key, the value got and what was expected, e.g.
``hbfd.toml: masses[2] must be positive (kg), got -0.5``.

Examples
--------
>>> from hapticlib.devicefile import parse_device, device_to_toml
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

import difflib
import math
import numbers
import os
import tomllib
from collections.abc import Mapping

from hapticlib.device import Device

__all__ = ["load_device", "parse_device", "device_to_toml", "ALLOWED_KEYS"]

#: Every key a device file may hold, with its unit (for the error messages).
_UNITS = {
    "name": "a string",
    "sample_time": "s",
    "masses": "kg",
    "stiffness": "N/m",
    "damping_ratio": "dimensionless, eq. (28)",
    "damping": "N·s/m",
    "ground_damping": "N·s/m",
}
ALLOWED_KEYS = tuple(sorted(_UNITS))
_REQUIRED = ("sample_time", "masses", "stiffness", "ground_damping")


def read_text_file(source: str, kind: str) -> str:
    """The UTF-8 text of a file; every failure a ``ValueError`` that starts with the path.

    ``kind`` names the file in the messages ("device file", "scenario file").
    """
    try:
        with open(source, "rb") as fh:
            raw = fh.read()
    except FileNotFoundError:
        raise ValueError(f"{source}: no such {kind}") from None
    except IsADirectoryError:
        raise ValueError(f"{source}: is a directory, expected a {kind}") from None
    except OSError as exc:
        raise ValueError(f"{source}: cannot read {kind} ({exc.strerror or exc})") from None
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"{source}: {kind} is not valid UTF-8 (byte {exc.start}: {exc.reason})") from None


def toml_mapping(text_or_dict, source: str, caller: str) -> dict:
    """A dict from TOML text (malformed TOML is a ``ValueError`` naming ``source``) or a mapping.

    Anything else is a ``TypeError`` naming ``caller``: a programming error, not a bad file.
    """
    if isinstance(text_or_dict, str):
        try:
            return tomllib.loads(text_or_dict)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{source}: malformed TOML: {exc}") from None
    if isinstance(text_or_dict, Mapping):
        return dict(text_or_dict)
    raise TypeError(f"{caller} expects TOML text or a dict, got {type(text_or_dict).__name__}")


def load_device(path) -> Device:
    """Load a device from a TOML file.

    Parameters
    ----------
    path : str or os.PathLike
        The device file (format: see the module docstring).

    Returns
    -------
    Device
        The validated device.

    Raises
    ------
    ValueError
        If the file is missing, a directory, unreadable, not UTF-8, not valid TOML, or its
        contents do not describe a valid device. The message starts with the path.
    """
    source = os.fspath(path)
    text = read_text_file(source, "device file")
    return parse_device(text, source=source)


def parse_device(text_or_dict, source: str = "<string>") -> Device:
    """Build a device from TOML text or from an already-parsed mapping.

    Parameters
    ----------
    text_or_dict : str or Mapping
        TOML text, or the dict :func:`tomllib.loads` would return for it.
    source : str, optional
        Name of the origin (a file name), used at the start of every error message.

    Returns
    -------
    Device
        The validated device. With ``damping_ratio`` it is built by
        :meth:`Device.from_damping_ratio`, with ``damping`` directly.

    Raises
    ------
    ValueError
        If the TOML is malformed or does not describe a valid device.
    TypeError
        If ``text_or_dict`` is neither a string nor a mapping.
    """
    data = toml_mapping(text_or_dict, source, "parse_device")

    def fail(message):
        raise ValueError(f"{source}: {message}")

    # Keys: unknown, missing, damping form.
    for key in data:
        if key not in _UNITS:
            close = difflib.get_close_matches(str(key), ALLOWED_KEYS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            fail(f"unknown key {key!r}{hint}; allowed keys: {', '.join(ALLOWED_KEYS)}")
    for key in _REQUIRED:
        if key not in data:
            fail(f"missing required key {key!r} ({_UNITS[key]})")
    has_ratio, has_damping = "damping_ratio" in data, "damping" in data
    if has_ratio and has_damping:
        fail(
            f"give either 'damping_ratio' or 'damping', not both "
            f"(got damping_ratio = {data['damping_ratio']!r} and damping = {data['damping']!r})"
        )
    if not (has_ratio or has_damping):
        fail(
            "missing damping: give 'damping_ratio' (eq. (28)) or 'damping' "
            "(len(masses) - 1 values in N·s/m)"
        )

    def number(label, value, *, lower):
        """A finite float, > 0 (``lower='positive'``) or >= 0 (``'non-negative'``)."""
        unit = _UNITS[label.split("[")[0]]
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            fail(f"{label} must be a number ({unit}), got {value!r}")
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            fail(f"{label} must be finite ({unit}), got {value!r}")
        if (lower == "positive" and not x > 0) or (lower == "non-negative" and x < 0):
            fail(f"{label} must be {lower} ({unit}), got {value!r}")
        return x

    def number_list(key, *, lower, length=None):
        values = data[key]
        if not isinstance(values, (list, tuple)):
            fail(f"{key} must be a list of numbers ({_UNITS[key]}), got {values!r}")
        if length is not None and len(values) != length:
            fail(
                f"{key} must have {length} values (len(masses) - 1, one between each pair "
                f"of neighbouring masses), got {len(values)}: {list(values)!r}"
            )
        return [number(f"{key}[{i}]", v, lower=lower) for i, v in enumerate(values)]

    name = data.get("name", "device")
    if not isinstance(name, str):
        fail(f"name must be a string, got {name!r}")
    sample_time = number("sample_time", data["sample_time"], lower="positive")
    masses = number_list("masses", lower="positive")
    if not masses:
        fail("masses must hold at least one mass (kg), got []")
    n = len(masses)
    stiffness = number_list("stiffness", lower="positive", length=n - 1)
    ground_damping = number("ground_damping", data["ground_damping"], lower="non-negative")
    if has_ratio:
        ratio = number("damping_ratio", data["damping_ratio"], lower="non-negative")
        return Device.from_damping_ratio(
            masses, stiffness, ratio, ground_damping, sample_time, name=name
        )
    damping = number_list("damping", lower="non-negative", length=n - 1)
    return Device(masses, stiffness, damping, ground_damping, sample_time, name=name)


def _toml_string(s: str) -> str:
    """``s`` as a TOML basic string (quotes, backslashes and control characters escaped)."""
    escapes = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}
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


def device_to_toml(device: Device) -> str:
    """Write a device as the TOML text of a device file.

    The element dampers are written explicitly (``damping = [...]``) and every float with
    :func:`repr`, so ``parse_device(device_to_toml(d)) == d`` holds exactly.

    Parameters
    ----------
    device : Device
        The device to write.

    Returns
    -------
    str
        TOML text (ends with a newline).
    """
    return "\n".join(
        [
            f"name = {_toml_string(device.name)}",
            f"sample_time = {float(device.sample_time)!r}  # s",
            f"masses = {_toml_list(device.masses)}  # kg, handle ... actuator",
            f"stiffness = {_toml_list(device.stiffness)}  # N/m",
            f"damping = {_toml_list(device.damping)}  # N·s/m",
            f"ground_damping = {float(device.ground_damping)!r}  # N·s/m",
            "",
        ]
    )
