"""The tables of a scenario file (:mod:`hapticlib.io.scenario`): their keys, and one reader each.

:data:`SCHEMA` lists the keys of every table with their units and whether they are required;
:func:`_table` holds a table to it (no unknown key, with a suggestion; no missing one). The
readers below turn each table into the object that checks its values (a
:class:`~hapticlib.verify.loop.Latency`, the device, the coupling's gains, the PD loop, a
:class:`~hapticlib.model.human.Grasp`, the :class:`~hapticlib.sim.environment.Scene`, the verdict's
window), and check what ties the tables together (``O_e`` outside every object at the start, a
verdict that fits in the run). :mod:`hapticlib.io.scenario` assembles them and re-exports
:data:`SCHEMA`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np

from .. import _checks
from ..design.couplings import PDController
from ..design.network import NETWORKS, network
from ..errors import HapticlibError, InputError, InputTypeError
from ..model.human import GRASPS, Grasp
from ..sim import blascheck
from ..sim.environment import ConvexPolygon, Disk, HalfPlane, Scene, contacts
from ..sim.verdict import verdict_span
from ..units import number
from ..verify.latencies import DELAY_PLACES, latency
from .devicefile import read_device_file, velocity_table

__all__ = ["SCHEMA"]

#: Every table of a scenario file: ``{key: (unit or type, required)}``.
SCHEMA = {
    "top level": {
        "name": ("a string", False),
        "device": ("the path of a device file, relative to the scenario file", True),
        "ground_damping": ("N·s/m", False),
        "display": ("impedance | admittance", True),
        "environment": ("penalty | constraint", True),
        "duration": ("s", True),
        "delay": ("true or false, or a number of samples", True),
        "delay_at": ("actuator | environment", False),
        "coulomb": ("N", False),
        "encoder_resolution": ("m", False),
        "force_resolution": ("N", False),
        "force_noise": ("N rms", False),
        "seed": ("a non-negative integer", True),
        "substeps": ("an integer from 1 to 1000", False),
        "start": ("m", False),
        "coupling": ("a table", True),
        "controller": ("a table", False),
        "human": ("a table", True),
        "scene": ("a table", True),
        "verdict": ("a table", False),
        "passivity": ("a table", False),
        "velocity": ("a table", False),
        "actuator_lag": ("s", False),
    },
    "passivity": {
        "controller": ("true or false", True),
        "energy_reserve": ("J", False),
        "force_limit": ("N", False),
    },
    "velocity": {
        "filter": ("difference | lowpass | butterworth | average", True),
        "cutoff_hz": ("Hz (lowpass, butterworth)", False),
        "samples": ("an integer (average)", False),
    },
    "coupling impedance": {"k_c": ("N/m", True), "b_c": ("N·s/m", True)},
    "coupling admittance": {"m_c": ("kg", True), "b_c": ("N·s/m", True)},
    "controller": {"k_p": ("N/m", True), "k_d": ("N·s/m", True)},
    "human": {
        "grasp": ("a preset name or a table", True),
        "after_release": ("a preset name or a table", False),
        "waypoints": ("[[t (s), x (m), y (m)], ...]", True),
        "release_time": ("s", False),
    },
    "grasp": {"mass": ("kg", True), "damping": ("N·s/m", True), "stiffness": ("N/m", True)},
    "scene": {
        "radius": ("m", True),
        "k_obj": ("N/m", False),
        "m_e": ("kg", False),
        "objects": ("an array of tables [[scene.objects]]", False),
    },
    "halfplane": {
        "type": ("a string", True),
        "point": ("[x, y] in m, on the boundary", True),
        "normal": ("[nx, ny], the outward normal", True),
    },
    "disk": {"type": ("a string", True), "center": ("[x, y] in m", True), "radius": ("m", True)},
    "polygon": {"type": ("a string", True), "vertices": ("[[x, y], ...] in m", True)},
    "verdict": {"after": ("s", False), "window": ("s", False)},
}
_SETUP_OPTIONS = (
    "coulomb",
    "encoder_resolution",
    "force_resolution",
    "force_noise",
    "substeps",
    "start",
    "actuator_lag",
)
_OBJECTS = {"halfplane": HalfPlane, "disk": Disk, "polygon": ConvexPolygon}
_COUPLING_WHAT = {"k_c": "coupling stiffness", "m_c": "coupling mass"}

#: Deepest allowed penetration of O_e into an object at the start (m).
_START_TOLERANCE = 1e-9


def _table(value, label: str, schema: str, prefix: str = "") -> Mapping:
    """``value`` as a table whose keys follow ``SCHEMA[schema]`` (none unknown, none missing)."""
    keys = SCHEMA[schema]
    if not isinstance(value, Mapping):
        raise InputTypeError(f"{label} must be a table, got {value!r}")
    where = (
        "at the top level"
        if not label
        else f"in {label if label.startswith('scene.objects') else f'[{label}]'}"
    )
    _checks.unknown_keys(value, keys, where=where, prefix=prefix)
    for key, (unit, required) in keys.items():
        if required and key not in value:
            raise InputError(f"missing required key {prefix + key!r} {where} ({unit})")
    return value


def _delay(value, at):
    """The ``delay`` and ``delay_at`` keys as a :class:`~hapticlib.verify.loop.Latency`."""
    if not isinstance(value, (bool, int, float)):
        raise InputTypeError(f"delay must be true, false or a number of samples, got {value!r}")
    with _checks.located("", ""):
        return latency(value, _checks.choice("delay_at", at, DELAY_PLACES))


def _device(data, base_dir):
    """``(device, path, device file)``: the device (``ground_damping`` applied) and its file's
    :class:`~hapticlib.io.devicefile.DeviceFile` (how it closes the loop, the scenario's
    defaults)."""
    path = _checks.text(
        "device", data["device"], "the path of a device file (relative to the scenario file)"
    )
    full = os.path.normpath(os.path.join(base_dir, path)) if base_dir else path
    try:
        read = read_device_file(full)
    except HapticlibError as exc:
        raise type(exc)(f"device = {path!r}: {exc}") from None
    device = read.device
    if "ground_damping" in data:
        if device.kind != "chain":  # a measured response or a state-space model has no b4
            raise InputError(
                f"ground_damping overrides a lumped-mass chain's ground damper b4 (N·s/m), but "
                f"device = {path!r} gives a {device.kind} device, which has none to change; "
                "remove ground_damping, or use a device file with masses"
            )
        b4 = data["ground_damping"]
        device = device.replace(ground_damping=b4)
        device = device.replace(
            name=f"{device.name} (b4 = {number(device.ground_damping, 6)} N·s/m)"
        )
    if device.kind != "chain":
        raise InputError(
            f"device = {path!r} gives a {device.kind} device; the simulator integrates a "
            "lumped-mass chain (masses, stiffness, damping), which a scenario's device file must "
            "give"
        )
    return device, full, read


def _coupling(display, value):
    net = network(display)
    keys = SCHEMA[f"coupling {display}"]
    if isinstance(value, Mapping):
        takes = " and ".join(f"{k} ({u})" for k, (u, _) in keys.items())
        for other in NETWORKS:
            for key in value:
                if key in SCHEMA[f"coupling {other}"] and key not in keys:
                    raise InputError(
                        f"coupling.{key} is the {other} display's {_COUPLING_WHAT[key]}; an "
                        f"{display} display's [coupling] takes {takes}"
                    )
    value = _table(value, "coupling", f"coupling {display}", "coupling.")
    with _checks.located("", "coupling."):
        return net(*(value[k] for k in net.gain_names)).gains


def _controller(display, value):
    if not network(display).needs_controller:
        if value is not None:
            raise InputError(
                "[controller] is the admittance display's PD loop (eq. 30); an impedance display "
                f"takes none, got controller = {value!r}"
            )
        return None
    if value is None:
        raise InputError(
            "an admittance display needs a [controller] table: the PD loop of eq. (30), "
            "k_p (N/m) and k_d (N·s/m)"
        )
    value = _table(value, "controller", "controller", "controller.")
    with _checks.located("", "controller."):
        return PDController(value["k_p"], value["k_d"])


def _grasp(label, value):
    """A preset name or a ``{mass, damping, stiffness}`` table."""
    if isinstance(value, str):
        return GRASPS[_checks.choice(label, value, tuple(GRASPS))]
    if not isinstance(value, Mapping):
        raise InputTypeError(
            f"{label} must be a preset name ({', '.join(GRASPS)}) or a table {{mass, damping, "
            f"stiffness}}, got {value!r}"
        )
    value = _table(value, label, "grasp", f"{label}.")
    with _checks.located("", f"{label}."):
        return Grasp(**value)


def _scene(value):
    value = _table(value, "scene", "scene", "scene.")
    objects = value.get("objects", [])
    if not isinstance(objects, (list, tuple)):
        raise InputTypeError(
            f"scene.objects must be an array of tables ([[scene.objects]]), got {objects!r}"
        )
    objs = tuple(_object(f"scene.objects[{i}]", o) for i, o in enumerate(objects))
    fields = {k: value[k] for k in ("radius", "k_obj", "m_e") if k in value}
    with _checks.located("", "scene."):
        return Scene(objects=objs, **fields)


def _object(label, value):
    if not isinstance(value, Mapping):
        raise InputTypeError(f"{label} must be a table, got {value!r}")
    if "type" not in value:
        raise InputError(f"missing required key {label + '.type'!r} ({' | '.join(_OBJECTS)})")
    kind = _checks.choice(f"{label}.type", value["type"], tuple(_OBJECTS))
    _table(value, f"{label} (a {kind})", kind, f"{label}.")
    with _checks.located("", f"{label}."):
        return _OBJECTS[kind](**{k: v for k, v in value.items() if k != "type"})


def _check_start(scene, start):
    """O_e must not start inside an object (the first sample would throw it out). The check is
    the scenario's first compiled call: numba's BLAS check finds scipy's BLAS modules loaded
    (:func:`hapticlib.sim.blascheck.preload`)."""
    blascheck.preload()
    normals = np.zeros((len(scene.objects) + 1, 2))
    depths = np.zeros(len(scene.objects) + 1)
    for i, o in enumerate(scene.objects):
        arrays = Scene(objects=(o,), radius=scene.radius).arrays()
        if (
            contacts(start[0], start[1], scene.radius, *arrays, normals, depths)
            and depths[0] > _START_TOLERANCE
        ):
            where = "start" if start != (0.0, 0.0) else "start (default [0, 0])"
            raise InputError(
                f"{where} = [{start[0]:g}, {start[1]:g}] m puts O_e (scene.radius = "
                f"{scene.radius:g} m) {depths[0]:.3g} m inside scene.objects[{i}]; it must start "
                "outside every object"
            )


def _verdict(value, intent, setup):
    value = _table(value, "verdict", "verdict", "verdict.")
    T = setup.device.sample_time
    with _checks.located("", "verdict."):
        if "after" in value:
            after = _checks.number("after", value["after"], "s", nonnegative=True)
            what = f"verdict.after = {after:g} s"
        else:
            after = 0.0 if intent.release_time is None else intent.release_time
            what = (
                f"verdict.after = {after:g} s (default: "
                f"{'human.release_time' if intent.release_time is not None else '0'})"
            )
        window = (
            _checks.number("window", value["window"], "s", positive=True)
            if "window" in value
            else 0.5
        )
    need = verdict_span(T, after=after, window=window)
    if need > setup.n_steps * T + 1e-12:
        raise InputError(
            f"the verdict does not fit in the run: it judges the oscillation after {what} over "
            f"windows of verdict.window = {window:g} s (and the envelope's), which needs {need:g} "
            "s with the verdict's high-pass settling at each end, and duration is "
            f"{setup.n_steps * T:g} s"
        )
    return after, window


def _velocity(value):
    """The ``[velocity]`` table: the coupling's damper's velocity estimator (as a device
    file's, :func:`hapticlib.io.devicefile.velocity_table`)."""
    v = _table(value, "velocity", "velocity", "velocity.")
    return velocity_table(v)
