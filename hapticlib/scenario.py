"""Simulation scenarios as TOML files: one trial of :func:`hapticlib.simulator.simulate`.

A scenario file names a device file and describes everything else a trial needs -- the
architecture, the coupling gains, the human, the scene and when to judge stability -- in SI
units::

    name = "impedance display, worst case: rigid slot, hands-off release"   # optional (default: file stem)
    device = "../devices/hbfd.toml"     # path of a device file, relative to the scenario file
    ground_damping = 1.2                # N·s/m, optional: override the device file's b4
    display = "impedance"               # impedance | admittance
    environment = "impedance"           # impedance (penalty) | admittance (constraint, god-object)
    duration = 3.0                      # s
    delay = true                        # one-sample implementation delay (section VI)
    coulomb = 1.0                       # N, Coulomb friction at the actuator (optional, default 0)
    encoder_resolution = 1.5e-5         # m (optional, default the HBFD's 0.015 mm; 0: none)
    force_resolution = 0.05             # N (optional, default the HBFD's 0.05 N; 0: none)
    force_noise = 0.0                   # N rms, load-cell noise (optional, default 0)
    seed = 1                            # required: seed of the noise, so a run is reproducible
    substeps = 4                        # optional, 1 to 1000 (default 4)
    start = [0.0, 0.0]                  # m, optional: where the handle, the device and O_e start

    [coupling]          # impedance display: k_c (N/m), b_c (N·s/m); admittance display: m_c (kg), b_c (N·s/m)
    k_c = 50e3
    b_c = 100.0

    # [controller]      # admittance display only (required there, rejected otherwise): PD loop of eq. (30)
    # k_p = 50e3        # N/m
    # k_d = 100.0       # N·s/m

    [human]
    grasp = "loose"                     # a preset (hands_off | loose | rigid) or {mass = kg, damping = N·s/m, stiffness = N/m}
    after_release = "hands_off"         # optional (default hands_off); only with release_time
    waypoints = [[0.0, 0.0, 0.0], [0.2, 0.04, 0.0]]   # [t (s), x (m), y (m)] of the hand set-point
    release_time = 0.5                  # s, optional: when the operator lets go (before the end)

    [scene]
    radius = 0.005                      # m, radius of the moving circle O_e
    k_obj = 500e3                       # N/m, optional (default environment.K_OBJ)
    m_e = 0.02                          # kg, optional (default environment.M_E)
    [[scene.objects]]                   # optional, any number: the fixed objects
    type = "halfplane"                  # halfplane {point, normal} | disk {center, radius} | polygon {vertices}
    point = [0.005, 0.0]                # m, a point of the boundary
    normal = [-1.0, 0.0]                # outward normal (any length but 0)

    [verdict]                           # optional
    after = 0.5                         # s: the event (release or grasp) after which stability is judged
                                        #    (default: human.release_time, or 0)
    window = 0.5                        # s (default 0.5)

Required: ``device``, ``display``, ``environment``, ``duration``, ``delay``, ``seed``, both keys
of ``[coupling]``, ``human.grasp``, ``human.waypoints``, ``scene.radius``, and ``[controller]``
(both keys) on an admittance display; the rest is optional. Disks are
``{type = "disk", center = [x, y], radius = R}`` (m) and polygons
``{type = "polygon", vertices = [[x, y], ...]}`` (m, at least 3, strictly convex, either
orientation). The gains of the :class:`Scenario` are ``(k_c, b_c)`` for an impedance display
and ``(m_c, b_c)`` for an admittance display, as :func:`~hapticlib.simulator.simulate` takes
them.

Everything is checked before anything runs, in the style of :mod:`hapticlib.devicefile`: a
missing, unreadable or malformed file, an unknown key (at any level, with a suggestion), a
missing required key, a wrong type, a value out of range, NaN or infinity, a display or
environment name that does not exist, coupling keys that belong to the other display, a
``[controller]`` on an impedance display or none on an admittance display, a bad object, an
``O_e`` that starts inside an object, a release after the end, a verdict that does not fit in
the run -- each raises a :class:`ValueError` whose message starts with the scenario file and
names the key, the value got and what was expected, e.g.
``slot.toml: coupling.m_c is the admittance display's coupling mass; an impedance display's
[coupling] takes k_c (N/m) and b_c (N·s/m)``. Errors of the device file are passed through
after the scenario's name, and errors of the dataclasses (:class:`~hapticlib.simulator.Setup`,
:class:`~hapticlib.environment.Scene`, ...) get the file name and the key in front.

Examples
--------
>>> from hapticlib.scenario import parse_scenario
>>> s = parse_scenario('''
... device = "data/devices/hbfd.toml"
... display = "impedance"
... environment = "admittance"
... duration = 1.0
... delay = false
... seed = 0
... [coupling]
... k_c = 30e3
... b_c = 100.0
... [human]
... grasp = "hands_off"
... waypoints = [[0.0, 0.0, 0.0]]
... [scene]
... radius = 0.005
... ''', source="doc.toml")
>>> s.gains, s.setup.n_steps, s.verdict_after, s.name
((30000.0, 100.0), 1000, 0.0, 'doc')
"""

from __future__ import annotations

import contextlib
import difflib
import inspect
import math
import numbers
import os
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .device import HBFD_ENCODER_RESOLUTION, HBFD_FORCE_RESOLUTION
from .devicefile import load_device, read_text_file, toml_mapping
from .displays import PDController
from .environment import K_OBJ, M_E, ConvexPolygon, Disk, HalfPlane, Scene, contacts
from .human import GRASPS, Grasp, Intent
from .simulator import DISPLAYS, ENVIRONMENTS, Result, Setup, Verdict, simulate, stability_verdict

__all__ = ["Scenario", "load_scenario", "parse_scenario", "write_log_csv", "MAX_SAMPLES"]

#: The longest run a scenario may ask for, in samples (the log is 128 bytes a sample).
MAX_SAMPLES = 1_000_000

#: Top-level keys with their units or types (for the error messages).
_TOP = {
    "name": "a string",
    "device": "the path of a device file, relative to the scenario file",
    "ground_damping": "N·s/m",
    "display": "impedance | admittance",
    "environment": "impedance | admittance",
    "duration": "s",
    "delay": "true or false",
    "coulomb": "N",
    "encoder_resolution": "m",
    "force_resolution": "N",
    "force_noise": "N rms",
    "seed": "a non-negative integer",
    "substeps": "an integer from 1 to 1000",
    "start": "m",
    "coupling": "a table",
    "controller": "a table",
    "human": "a table",
    "scene": "a table",
    "verdict": "a table",
}
_REQUIRED = ("device", "display", "environment", "duration", "delay", "seed", "coupling", "human", "scene")
_COUPLING = {
    "impedance": {"k_c": "N/m", "b_c": "N·s/m"},
    "admittance": {"m_c": "kg", "b_c": "N·s/m"},
}
_COUPLING_WHAT = {"k_c": "coupling stiffness", "m_c": "coupling mass"}
_CONTROLLER = {"k_p": "N/m", "k_d": "N·s/m"}
_HUMAN = {
    "grasp": "a preset name or a table",
    "after_release": "a preset name or a table",
    "waypoints": "[[t (s), x (m), y (m)], ...]",
    "release_time": "s",
}
_GRASP = {"mass": "kg", "damping": "N·s/m", "stiffness": "N/m"}
_SCENE = {"radius": "m", "k_obj": "N/m", "m_e": "kg", "objects": "an array of tables [[scene.objects]]"}
_OBJECTS = {
    "halfplane": {"type": "a string", "point": "[x, y] in m, on the boundary", "normal": "[nx, ny], the outward normal"},
    "disk": {"type": "a string", "center": "[x, y] in m", "radius": "m"},
    "polygon": {"type": "a string", "vertices": "[[x, y], ...] in m"},
}
_VERDICT = {"after": "s", "window": "s"}

#: Deepest allowed penetration of O_e into an object at the start (m).
_START_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Scenario:
    """One simulated trial: the setup, the coupling gains and when to judge stability.

    Attributes
    ----------
    setup : Setup
        Everything but the gains.
    gains : tuple
        ``(k_c, b_c)`` (N/m, N·s/m) on an impedance display, ``(m_c, b_c)`` (kg, N·s/m) on an
        admittance display.
    verdict_after, verdict_window : float
        ``after`` and ``window`` of :func:`~hapticlib.simulator.stability_verdict`, s.
    name : str
        A label (the file's ``name``, or its stem).
    source : str
        Where the scenario came from (the file name).
    """

    setup: Setup
    gains: tuple
    verdict_after: float
    verdict_window: float
    name: str
    source: str

    def run(self, *, progress: bool | None = False) -> tuple[Result, Verdict]:
        """Simulate the trial and judge it: ``(result, verdict)``."""
        result = simulate(self.setup, self.gains, progress=progress)
        verdict = stability_verdict(result, after=self.verdict_after, window=self.verdict_window)[0]
        return result, verdict


def load_scenario(path) -> Scenario:
    """Load a scenario from a TOML file (format: see the module docstring).

    The device file is looked up relative to the scenario file's directory.

    Raises
    ------
    ValueError
        If the file is missing, a directory, unreadable, not UTF-8, not valid TOML, or does
        not describe a valid scenario. The message starts with the path.
    """
    source = os.fspath(path)
    text = read_text_file(source, "scenario file")
    return parse_scenario(text, source=source, base_dir=os.path.dirname(source))


def parse_scenario(text_or_dict, source: str = "<string>", base_dir=None) -> Scenario:
    """Build a scenario from TOML text or from an already-parsed mapping.

    Parameters
    ----------
    text_or_dict : str or Mapping
        TOML text, or the dict :func:`tomllib.loads` would return for it.
    source : str, optional
        Name of the origin (a file name), at the start of every error message; its stem is
        the default ``name``.
    base_dir : str or os.PathLike, optional
        Directory a relative ``device`` path is relative to (default: the current directory).

    Raises
    ------
    ValueError
        If the TOML is malformed or does not describe a valid scenario.
    TypeError
        If ``text_or_dict`` is neither a string nor a mapping.
    """
    return _Parser(source, base_dir).scenario(toml_mapping(text_or_dict, source, "parse_scenario"))


class _Parser:
    """The checks, with the source name for the messages."""

    def __init__(self, source, base_dir):
        self.source = str(source)
        self.base_dir = "" if base_dir is None else os.fspath(base_dir)

    # --- helpers -------------------------------------------------------------------------

    def fail(self, message):
        raise ValueError(f"{self.source}: {message}")

    def keys(self, data, allowed, where, prefix=""):
        """Reject keys of ``data`` not in ``allowed``; ``where`` names the table."""
        for key in data:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                self.fail(f"unknown key {prefix + str(key)!r} {where}{hint}; allowed keys: {', '.join(sorted(allowed))}")

    def required(self, data, keys, where, prefix, units):
        for key in keys:
            if key not in data:
                self.fail(f"missing required key {prefix + key!r} {where} ({units[key]})")

    def table(self, label, value):
        if not isinstance(value, Mapping):
            self.fail(f"{label} must be a table, got {value!r}")
        return value

    def number(self, label, value, unit, *, lower=None):
        """A finite float; ``lower`` is None, ``'positive'`` or ``'non-negative'``."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            self.fail(f"{label} must be a number ({unit}), got {value!r}")
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            self.fail(f"{label} must be finite ({unit}), got {value!r}")
        if (lower == "positive" and not x > 0) or (lower == "non-negative" and x < 0):
            self.fail(f"{label} must be {lower} ({unit}), got {value!r}")
        return x

    def integer(self, label, value, what, lo, hi=None):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < lo or (hi is not None and value > hi):
            self.fail(f"{label} must be {what}, got {value!r}")
        return int(value)

    def string(self, label, value, what="a string"):
        if not isinstance(value, str):
            self.fail(f"{label} must be {what}, got {value!r}")
        return value

    def choice(self, label, value, options):
        self.string(label, value, "one of " + ", ".join(repr(o) for o in options))
        if value not in options:
            close = difflib.get_close_matches(value, options, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            self.fail(f"{label} must be one of {', '.join(repr(o) for o in options)}, got {value!r}{hint}")
        return value

    def pair(self, label, value, unit):
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            self.fail(f"{label} must be a pair [x, y] of numbers ({unit}), got {value!r}")
        return tuple(self.number(f"{label}[{i}]", v, unit) for i, v in enumerate(value))

    def build(self, label, factory, *args, **kwargs):
        """Call a validating constructor; its ValueError gets the file and ``label`` in front."""
        try:
            return factory(*args, **kwargs)
        except ValueError as exc:
            self.fail(f"{label}: {exc}")

    # --- the file ------------------------------------------------------------------------

    def scenario(self, data) -> Scenario:
        top = "at the top level"
        self.keys(data, _TOP, top)
        self.required(data, _REQUIRED, top, "", _TOP)

        stem = os.path.splitext(os.path.basename(self.source))[0] or "scenario"
        name = self.string("name", data.get("name", stem))
        device = self.device(data)
        display = self.choice("display", data["display"], DISPLAYS)
        environment = self.choice("environment", data["environment"], ENVIRONMENTS)
        duration = self.number("duration", data["duration"], "s", lower="positive")
        n_steps = int(round(duration / device.sample_time))
        if n_steps > MAX_SAMPLES:
            self.fail(f"duration = {data['duration']!r} s is {n_steps} samples at the device's sample time "
                      f"{device.sample_time:g} s; at most {MAX_SAMPLES} samples")
        if not isinstance(data["delay"], bool):
            self.fail(f"delay must be true or false, got {data['delay']!r}")
        delay = data["delay"]
        seed = self.integer("seed", data["seed"], "a non-negative integer (the seed of the force noise)", 0)
        options = {}
        for key, default, lower in (("coulomb", 0.0, "non-negative"), ("encoder_resolution", HBFD_ENCODER_RESOLUTION, "non-negative"),
                                    ("force_resolution", HBFD_FORCE_RESOLUTION, "non-negative"),
                                    ("force_noise", 0.0, "non-negative")):
            options[key] = self.number(key, data[key], _TOP[key], lower=lower) if key in data else default
        substeps = self.integer("substeps", data["substeps"], "an integer from 1 to 1000", 1, 1000) if "substeps" in data else 4
        start = self.pair("start", data["start"], "m") if "start" in data else (0.0, 0.0)

        gains = self.coupling(display, data["coupling"])
        controller = self.controller(display, data.get("controller"))
        if display == "admittance" and device.n < 2:
            self.fail(f"display = 'admittance' needs a load cell: a device of at least 2 masses, "
                      f"and device = {data['device']!r} has {device.n}")
        grasp, after_release, intent = self.human(data["human"], duration)
        scene = self.scene(data["scene"])
        self.check_start(scene, start)
        after, window = self.verdict(data.get("verdict", {}), intent, duration, device.sample_time)

        setup = self.build("setup", Setup, device=device, display=display, environment=environment, scene=scene,
                           grasp=grasp, after_release=after_release, intent=intent, duration=duration, start=start,
                           controller=controller, delay=delay, substeps=substeps, seed=seed, **options)
        return Scenario(setup=setup, gains=gains, verdict_after=after, verdict_window=window, name=name,
                        source=self.source)

    def device(self, data):
        path = self.string("device", data["device"], "the path of a device file (relative to the scenario file)")
        full = os.path.normpath(os.path.join(self.base_dir, path)) if self.base_dir else path
        try:
            device = load_device(full)
        except ValueError as exc:
            self.fail(f"device = {path!r}: {exc}")
        if "ground_damping" in data:
            b4 = self.number("ground_damping", data["ground_damping"], "N·s/m", lower="non-negative")
            device = self.build("ground_damping", device.replace, ground_damping=b4,
                                name=f"{device.name} (b4 = {b4:g} N·s/m)")
        return device

    def coupling(self, display, value):
        value = self.table("coupling", value)
        allowed = _COUPLING[display]
        other = "admittance" if display == "impedance" else "impedance"
        takes = " and ".join(f"{k} ({u})" for k, u in allowed.items())
        for key in value:
            if key in _COUPLING[other] and key not in allowed:
                self.fail(f"coupling.{key} is the {other} display's {_COUPLING_WHAT[key]}; an {display} display's "
                          f"[coupling] takes {takes}")
        self.keys(value, allowed, "in [coupling]", "coupling.")
        self.required(value, allowed, f"in [coupling] of an {display} display", "coupling.", allowed)
        lower = "non-negative" if display == "impedance" else "positive"
        g = tuple(self.number(f"coupling.{k}", value[k], u, lower=lower) for k, u in allowed.items())
        if display == "impedance" and g == (0.0, 0.0):
            self.fail("coupling.k_c and coupling.b_c cannot both be zero (there would be no coupling)")
        return g

    def controller(self, display, value):
        if display == "impedance":
            if value is not None:
                self.fail(f"[controller] is the admittance display's PD loop (eq. 30); an impedance display takes "
                          f"none, got controller = {value!r}")
            return None
        if value is None:
            self.fail("an admittance display needs a [controller] table: the PD loop of eq. (30), "
                      "k_p (N/m) and k_d (N·s/m)")
        value = self.table("controller", value)
        self.keys(value, _CONTROLLER, "in [controller]", "controller.")
        self.required(value, _CONTROLLER, "in [controller]", "controller.", _CONTROLLER)
        k_p = self.number("controller.k_p", value["k_p"], "N/m", lower="non-negative")
        k_d = self.number("controller.k_d", value["k_d"], "N·s/m", lower="non-negative")
        return self.build("controller", PDController, k_p, k_d)

    def grasp(self, label, value):
        if isinstance(value, str):
            return GRASPS[self.choice(label, value, tuple(GRASPS))]
        if not isinstance(value, Mapping):
            self.fail(f"{label} must be a preset name ({', '.join(GRASPS)}) or a table {{mass, damping, stiffness}}, "
                      f"got {value!r}")
        self.keys(value, _GRASP, f"in [{label}]", f"{label}.")
        self.required(value, _GRASP, f"in [{label}]", f"{label}.", _GRASP)
        g = {k: self.number(f"{label}.{k}", value[k], u, lower="non-negative") for k, u in _GRASP.items()}
        return self.build(label, Grasp, **g)

    def human(self, value, duration):
        value = self.table("human", value)
        self.keys(value, _HUMAN, "in [human]", "human.")
        self.required(value, ("grasp", "waypoints"), "in [human]", "human.", _HUMAN)
        grasp = self.grasp("human.grasp", value["grasp"])
        wp = value["waypoints"]
        if not isinstance(wp, (list, tuple)) or not wp:
            self.fail(f"human.waypoints must be a non-empty list of [t (s), x (m), y (m)] triples, got {wp!r}")
        rows = []
        for i, w in enumerate(wp):
            if not isinstance(w, (list, tuple)) or len(w) != 3:
                self.fail(f"human.waypoints[{i}] must be a triple [t (s), x (m), y (m)], got {w!r}")
            rows.append(tuple(self.number(f"human.waypoints[{i}][{j}]", v, u) for j, (v, u) in enumerate(zip(w, ("s", "m", "m")))))
        release = None
        if "release_time" in value:
            release = self.number("human.release_time", value["release_time"], "s", lower="non-negative")
            if release >= duration:
                self.fail(f"human.release_time = {value['release_time']!r} s must be before the end of the run "
                          f"(duration = {duration:g} s)")
        if "after_release" in value:
            if release is None:
                self.fail("human.after_release needs human.release_time (s): without a release it would never apply")
            after_release = self.grasp("human.after_release", value["after_release"])
        else:
            after_release = GRASPS["hands_off"]
        intent = self.build("human.waypoints", Intent, waypoints=tuple(rows), release_time=release)
        return grasp, after_release, intent

    def scene(self, value):
        value = self.table("scene", value)
        self.keys(value, _SCENE, "in [scene]", "scene.")
        self.required(value, ("radius",), "in [scene]", "scene.", _SCENE)
        radius = self.number("scene.radius", value["radius"], "m", lower="positive")
        k_obj = self.number("scene.k_obj", value["k_obj"], "N/m", lower="positive") if "k_obj" in value else K_OBJ
        m_e = self.number("scene.m_e", value["m_e"], "kg", lower="positive") if "m_e" in value else M_E
        objects = value.get("objects", [])
        if not isinstance(objects, (list, tuple)):
            self.fail(f"scene.objects must be an array of tables ([[scene.objects]]), got {objects!r}")
        objs = tuple(self.object(f"scene.objects[{i}]", o) for i, o in enumerate(objects))
        return self.build("scene", Scene, objects=objs, radius=radius, k_obj=k_obj, m_e=m_e)

    def object(self, label, value):
        value = self.table(label, value)
        if "type" not in value:
            self.fail(f"missing required key {label + '.type'!r} ({' | '.join(_OBJECTS)})")
        kind = self.choice(f"{label}.type", value["type"], tuple(_OBJECTS))
        allowed = _OBJECTS[kind]
        self.keys(value, allowed, f"in {label} (a {kind})", f"{label}.")
        self.required(value, [k for k in allowed if k != "type"], f"in {label} (a {kind})", f"{label}.", allowed)
        if kind == "halfplane":
            point = self.pair(f"{label}.point", value["point"], "m")
            normal = self.pair(f"{label}.normal", value["normal"], "a direction, any length but 0")
            return self.build(label, HalfPlane, point, normal)
        if kind == "disk":
            center = self.pair(f"{label}.center", value["center"], "m")
            radius = self.number(f"{label}.radius", value["radius"], "m", lower="positive")
            return self.build(label, Disk, center, radius)
        vertices = value["vertices"]
        if not isinstance(vertices, (list, tuple)) or len(vertices) < 3:
            self.fail(f"{label}.vertices must be a list of at least 3 [x, y] pairs (m), got {vertices!r}")
        verts = tuple(self.pair(f"{label}.vertices[{i}]", v, "m") for i, v in enumerate(vertices))
        return self.build(f"{label}.vertices", ConvexPolygon, verts)

    def check_start(self, scene, start):
        """O_e must not start inside an object (the first sample would throw it out)."""
        normals = np.zeros((len(scene.objects) + 1, 2))
        depths = np.zeros(len(scene.objects) + 1)
        for i, o in enumerate(scene.objects):
            arrays = Scene(objects=(o,), radius=scene.radius).arrays()
            if contacts(start[0], start[1], scene.radius, *arrays, normals, depths) and depths[0] > _START_TOLERANCE:
                where = "start" if start != (0.0, 0.0) else "start (default [0, 0])"
                self.fail(f"{where} = [{start[0]:g}, {start[1]:g}] m puts O_e (scene.radius = {scene.radius:g} m) "
                          f"{depths[0]:.3g} m inside scene.objects[{i}]; it must start outside every object")

    def verdict(self, value, intent, duration, T):
        value = self.table("verdict", value)
        self.keys(value, _VERDICT, "in [verdict]", "verdict.")
        if "after" in value:
            after = self.number("verdict.after", value["after"], "s", lower="non-negative")
            what = f"verdict.after = {after:g} s"
        else:
            after = 0.0 if intent.release_time is None else intent.release_time
            what = f"verdict.after = {after:g} s (default: {'human.release_time' if intent.release_time is not None else '0'})"
        window = self.number("verdict.window", value["window"], "s", lower="positive") if "window" in value else 0.5
        # the sample arithmetic of stability_verdict: two windows, each padded by half its smoothing
        # length on both sides (the smoothing is the function's default)
        nwin = max(2, int(round(window / T)))
        k_after = int(round(after / T))
        n_steps = int(round(duration / T))
        smooth = inspect.signature(stability_verdict).parameters.get("smooth")
        pad = (max(1, int(round(smooth.default / T))) | 1) // 2 if smooth is not None else 0
        need = k_after + max(2 * nwin, nwin + 2 * pad)
        if need > n_steps:
            why = "" if 2 * nwin >= nwin + 2 * pad else f" (a window plus the verdict's {2 * pad * T:g} s of smoothing)"
            self.fail(f"the verdict does not fit in the run: it compares the first verdict.window = {window:g} s after "
                      f"{what} with the last one, which needs {need * T:g} s{why}, and duration is {n_steps * T:g} s")
        return after, window


def write_log_csv(result: Result, path, trial: int = 0) -> None:
    """Write one trial's log as CSV: a header ``t_s,<Result.column_names()>``, one row a sample.

    Every value is written with ``%.9e`` (negative zero as zero), so the same run gives the same
    bytes. The file is written to a temporary file in the same directory and renamed over
    ``path`` (:func:`os.replace`): a failure never leaves a partial or corrupted ``path``. A
    new file gets the permissions of the umask, an existing one keeps its own.

    Raises
    ------
    OSError
        If the file cannot be written; the message names ``path``.
    """
    path = os.fspath(path)
    data = np.column_stack([result.t, result.log[trial]]) + 0.0  # + 0.0: -0.0 -> 0.0
    header = ",".join(["t_s", *result.column_names()]) + "\n"
    directory = os.path.dirname(os.path.abspath(path))
    try:
        mode = os.stat(path).st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    try:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    except OSError as exc:
        raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(header.encode("ascii"))
            np.savetxt(fh, data, fmt="%.9e", delimiter=",")
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OSError(f"cannot write {path}: {exc.strerror or exc}") from None
        raise
