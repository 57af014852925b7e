"""Simulation scenarios as TOML files: one trial of :func:`hapticlib.sim.simulator.simulate`.

A scenario file names a device file and describes everything else a trial needs -- the
architecture, the coupling gains, the human, the scene and when to judge stability -- in SI
units::

    name = "impedance display, worst case: rigid slot, hands-off release"
                                        # optional (default: file stem)
    device = "../devices/hbfd.toml"     # path of a device file, relative to the scenario file
    ground_damping = 1.2                # N·s/m, optional: override the device file's b4
    display = "impedance"               # impedance | admittance
    environment = "penalty"             # penalty (the paper's impedance environment)
                                        #   | constraint (god-object)
    duration = 3.0                      # s
    delay = 1                           # latency in samples (true = 1, false = 0; fractional
                                        #   at the actuator)
    delay_at = "environment"            # optional: "actuator" (default; computation,
                                        #   amplifier) or "environment" (between the coupling
                                        #   and the environment: explicit integration,
                                        #   section VI)
    coulomb = 1.0                       # N, Coulomb friction at the actuator (optional, default 0)
    encoder_resolution = 1.5e-5         # m (optional, default the HBFD's 0.015 mm; 0: none)
    force_resolution = 0.05             # N (optional, default the HBFD's 0.05 N; 0: none)
    force_noise = 0.0                   # N rms, load-cell noise (optional, default 0)
    seed = 1                            # required: seed of the noise, so a run is reproducible
    substeps = 4                        # optional, 1 to 1000 (default 4)
    start = [0.0, 0.0]                  # m, optional: where the handle, the device and O_e start
    actuator_lag = 0.0                  # s, optional: a first-order lag between the held
                                        #   command and the actuator's force (amplifier, motor);
                                        #   default: the device file's (0 without one)

    [coupling]          # impedance display: k_c (N/m), b_c (N·s/m);
                        #   admittance display: m_c (kg), b_c (N·s/m)
    k_c = 50e3
    b_c = 100.0

    # [controller]      # admittance display only (required there, rejected otherwise):
                        #   PD loop of eq. (30)
    # k_p = 50e3        # N/m
    # k_d = 100.0       # N·s/m

    [human]
    grasp = "loose"                     # a preset (hands_off | loose | rigid) or
                                        #   {mass = kg, damping = N·s/m, stiffness = N/m}
    after_release = "hands_off"         # optional (default hands_off); only with release_time
    waypoints = [[0.0, 0.0, 0.0], [0.2, 0.04, 0.0]]   # [t (s), x (m), y (m)] of the hand set-point
    release_time = 0.5                  # s, optional: when the operator lets go (before the end)

    [scene]
    radius = 0.005                      # m, radius of the moving circle O_e
    k_obj = 500e3                       # N/m, optional (default environment.K_OBJ)
    m_e = 0.02                          # kg, optional (default environment.M_E)
    [[scene.objects]]                   # optional, any number: the fixed objects
    type = "halfplane"                  # halfplane {point, normal} | disk {center, radius}
                                        #   | polygon {vertices}
    point = [0.005, 0.0]                # m, a point of the boundary
    normal = [-1.0, 0.0]                # outward normal (any length but 0)

    [passivity]                         # optional: the time-domain passivity controller
                                        #   (Hannaford & Ryu 2002)
    controller = true                   # a variable damper at the actuator port that
                                        #   dissipates the observed excess
    energy_reserve = 0.0                # J the virtual side may lend before it acts
                                        #   (optional, default 0)
    force_limit = 400.0                 # N the damper never drives the command beyond
                                        #   (optional, default none)

    [velocity]                          # optional: the damper's velocity estimator
                                        #   (default: the device file's [velocity], or the
                                        #   first difference)
    filter = "lowpass"                  # difference | lowpass | butterworth | average
    cutoff_hz = 50.0                    # Hz (lowpass, butterworth) ... or samples = 4 (average)

    [verdict]                           # optional
    after = 0.5                         # s: the event (release or grasp) after which
                                        #   stability is judged (default: human.release_time,
                                        #   or 0)
    window = 0.5                        # s (default 0.5)

Required: ``device``, ``display``, ``environment``, ``duration``, ``delay``, ``seed``, both keys
of ``[coupling]``, ``human.grasp``, ``human.waypoints``, ``scene.radius``, and ``[controller]``
(both keys) on an admittance display; the rest is optional. Disks are
``{type = "disk", center = [x, y], radius = R}`` (m) and polygons
``{type = "polygon", vertices = [[x, y], ...]}`` (m, at least 3, strictly convex, either
orientation). The gains of the :class:`Scenario` are ``(k_c, b_c)`` for an impedance display
and ``(m_c, b_c)`` for an admittance display, as :func:`~hapticlib.sim.simulator.simulate` takes
them.

Everything is checked before anything runs, in the style of :mod:`hapticlib.io.devicefile`.
The parser is table-driven (:mod:`hapticlib.io.scenario_tables`, one reader a table):
:data:`SCHEMA` lists the keys of every table, with their units and whether they are required,
and the keys *are* the fields of the dataclasses that check the values
(:class:`~hapticlib.sim.simulator.Setup`, :class:`~hapticlib.model.human.Grasp`,
:class:`~hapticlib.sim.environment.Scene`, the couplings, ...). So the file's own checks are only
what belongs to the file: its keys, the choice of the display (which decides the coupling's
keys), the device path, and what ties tables together (a release before the end, a verdict
that fits in the run, ``O_e`` outside every object at the start). A missing, unreadable or
malformed file, an unknown key (at any level, with a suggestion), a missing required key, a
wrong type, a value out of range, NaN or infinity -- each raises a :class:`ValueError` (a
:class:`TypeError` for a wrong type) whose message starts with the scenario file and names the
key, the value got and what was expected, e.g.
``slot.toml: coupling.m_c is the admittance display's coupling mass; an impedance display's
[coupling] takes k_c (N/m) and b_c (N·s/m)``. Errors of the device file are passed through
after the scenario's name.

Examples
--------
>>> from hapticlib.io.scenario import parse_scenario
>>> s = parse_scenario('''
... device = "data/devices/hbfd.toml"
... display = "impedance"
... environment = "constraint"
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

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..design.network import network
from ..errors import InputError
from ..model.human import GRASPS, Intent
from ..sim.passivity import run_energy
from ..sim.simulator import (
    DEFAULT_CHANNELS,
    DISPLAYS,
    ENERGY_CHANNELS,
    Result,
    Setup,
    check_environment,
    simulate,
)
from ..sim.verdict import Verdict, stability_verdict
from ..units import number
from .files import read_text_file, toml_mapping
from .logs import write_csv
from .scenario_tables import (
    _SETUP_OPTIONS,
    SCHEMA,
    _check_start,
    _controller,
    _coupling,
    _delay,
    _device,
    _grasp,
    _scene,
    _table,
    _velocity,
    _verdict,
)

__all__ = [
    "Scenario",
    "Trial",
    "SCHEMA",
    "load_scenario",
    "parse_scenario",
    "write_log_csv",
    "MAX_SAMPLES",
]

#: The longest run a scenario may ask for, in samples (the log is 240 bytes a sample).
MAX_SAMPLES = 1_000_000
#: The channels a scenario's run logs.
LOGGED = DEFAULT_CHANNELS + ("E_obs", "alpha") + ENERGY_CHANNELS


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
        ``after`` and ``window`` of :func:`~hapticlib.sim.verdict.stability_verdict`, s.
    name : str
        A label (the file's ``name``, or its stem).
    source : str
        Where the scenario came from (the file name).
    device_file : str
        The device file it read.
    """

    setup: Setup
    gains: tuple
    verdict_after: float
    verdict_window: float
    name: str
    source: str
    device_file: str = ""

    def run(self, *, progress: bool | None = False) -> tuple[Result, Verdict]:
        """Simulate the trial and judge it: ``(result, verdict)``. The log holds the default
        channels, the passivity observer's and controller's, and the simulator's energy
        balance (:data:`~hapticlib.sim.simulator.ENERGY_CHANNELS`)."""
        result = simulate(self.setup, self.gains, progress=progress, channels=LOGGED)
        verdict = stability_verdict(result, after=self.verdict_after, window=self.verdict_window)[0]
        return result, verdict

    def trial(self, out, *, progress: bool | None = False) -> Trial:
        """:meth:`run` the trial, write its log to ``out`` (:func:`write_log_csv`) and say what
        it gave (:class:`Trial`: the verdict and the energy at both ports)."""
        result, verdict = self.run(progress=progress)
        write_log_csv(result, out)
        return Trial(self, verdict, run_energy(result), int(result.log.shape[1]), out)

    def with_loop(self, *, velocity=None, actuator_lag=None) -> Scenario:
        """The scenario with another velocity filter (the damper's) and actuator lag (s), each
        where given (``None``: the scenario's own), checked as a scenario file's are."""
        changes = {}
        if velocity is not None:
            changes["velocity"] = velocity
        if actuator_lag is not None:
            changes["actuator_lag"] = actuator_lag
        if not changes:
            return self
        return dataclasses.replace(self, setup=dataclasses.replace(self.setup, **changes))

    def files(self) -> tuple:
        """The files the scenario reads: itself and its device file (those that exist)."""
        return tuple(f for f in (self.source, self.device_file) if f and os.path.exists(f))


@dataclass(frozen=True)
class Trial:
    """A scenario's trial as run and logged (:meth:`Scenario.trial`): its verdict, the energy at
    both ports (:func:`~hapticlib.sim.passivity.run_energy`), how many samples the log
    holds and where it was written (``simulate``'s answer)."""

    scenario: Scenario
    verdict: Verdict
    energy: dict
    samples: int
    out: str

    @property
    def stable(self) -> bool:
        return self.verdict.stable

    def to_dict(self) -> dict:  # the JSON the command line prints (hapticlib.io.json_fields)
        sc, s = self.scenario, self.scenario.setup
        info = {"scenario": sc.name, **self.verdict.to_dict(), "energy": self.energy}
        info.update(samples=self.samples, out=self.out, display=s.display)
        info.update(environment=s.environment)
        info.update(zip(network(s.display).gain_names, sc.gains, strict=True))
        info.update(duration=s.duration, after=sc.verdict_after, window=sc.verdict_window)
        info.update(delay=s.delay.as_dict(), velocity=s.velocity.as_dict())
        info["actuator_lag_s"] = float(s.actuator_lag)
        return info

    def summary(self) -> str:
        """The trial's verdict and its energy at both ports, in words."""
        from ..verify.summaries import loop_phrase  # the words of the design reports, when asked

        sc, v = self.scenario, self.verdict
        s, net = sc.setup, network(sc.setup.display)
        gains = ", ".join(
            f"{n} = {number(g, 6)} {u}"
            for n, g, u in zip(net.gain_names, sc.gains, net.gain_units, strict=True)
        )
        head = (
            f"{sc.name}\n{s.display} display, {s.environment} environment, {gains}, "
            f"{loop_phrase(s.delay, s.velocity, s.actuator_lag)}: {self.samples} samples "
            f"({number(s.duration, 6)} s) written to {self.out}\n"
        )
        if v.verdict == "not excited":
            return head + v.describe()
        ports = "\n".join(
            f"energy at the {port} port: observed {number(e['observed_J'], 4)} J (lowest "
            f"{number(e['min_observed_J'], 3)} J), true {number(e['true_J'], 4)} J "
            f"(lowest {number(e['min_true_J'], 3)} J)"
            for port, e in self.energy.items()
        )
        line = v.describe()
        if not v.stable:  # the verdict that fails, in capitals
            line = v.verdict.upper() + line[len(v.verdict) :]
        return head + (
            f"{line} (after {number(sc.verdict_after, 6)} s)\n"
            f"{'oscillation-free' if v.oscillation_free else 'NOT oscillation-free'} (the paper's "
            f"tuning criterion): {number(v.amplitude * 1e3, 4)} mm peak-to-peak over the last "
            f"{number(sc.verdict_window, 6)} s, threshold {number(v.threshold * 1e3, 4)} mm\n"
            f"{ports}"
        )


def load_scenario(path) -> Scenario:
    """Load a scenario from a TOML file (format: see the module docstring).

    The device file is looked up relative to the scenario file's directory.

    Raises
    ------
    ValueError
        If the file is missing, not a regular file, too large, unreadable, not UTF-8, not
        valid TOML, or does not describe a valid scenario. The message starts with the path.
    TypeError
        If a value has the wrong type; the message starts with the path.
    """
    source = _checks.path("the scenario file", path)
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
        If ``text_or_dict`` is neither a string nor a mapping, or a value has the wrong type.
    """
    source = str(source)
    data = toml_mapping(text_or_dict, source, "parse_scenario")
    base_dir = "" if base_dir is None else os.fspath(base_dir)
    with _checks.located(source):
        return _scenario(data, source, base_dir)


def _scenario(data, source, base_dir) -> Scenario:
    _table(data, "", "top level")
    stem = os.path.splitext(os.path.basename(source))[0] or "scenario"
    name = _checks.label("name", data.get("name", stem))
    device, device_file, read = _device(data, base_dir)
    display = _checks.choice("display", data["display"], DISPLAYS)
    check_environment(data["environment"])
    gains = _coupling(display, data["coupling"])
    controller = _controller(display, data.get("controller"))
    human = _table(data["human"], "human", "human", "human.")
    grasp = _grasp("human.grasp", human["grasp"])
    after_release = (
        _grasp("human.after_release", human["after_release"])
        if "after_release" in human
        else GRASPS["hands_off"]
    )
    with _checks.located("", "human."):
        intent = Intent(waypoints=human["waypoints"], release_time=human.get("release_time"))
    if "after_release" in human and intent.release_time is None:
        raise InputError(
            "human.after_release needs human.release_time (s): without a release it would never "
            "apply"
        )
    scene = _scene(data["scene"])
    options = {key: data[key] for key in _SETUP_OPTIONS if key in data}
    options.setdefault("actuator_lag", read.actuator_lag)  # the device file's, unless set here
    delay = _delay(data["delay"], data.get("delay_at", "actuator"))
    passivity = _table(
        data.get("passivity", {"controller": False}), "passivity", "passivity", "passivity."
    )
    with _checks.located("", "passivity."):
        pc = _checks.flag("controller", passivity["controller"])
        reserve = _checks.number(
            "energy_reserve", passivity.get("energy_reserve", 0.0), "J", nonnegative=True
        )
        limit = (
            _checks.number("force_limit", passivity["force_limit"], "N", positive=True)
            if "force_limit" in passivity
            else math.inf
        )
    velocity = _velocity(data["velocity"]) if "velocity" in data else read.velocity
    setup = Setup(
        device=device,
        display=display,
        environment=data["environment"],
        scene=scene,
        grasp=grasp,
        after_release=after_release,
        intent=intent,
        duration=data["duration"],
        controller=controller,
        delay=delay,
        passivity=pc,
        energy_reserve=reserve,
        force_limit=limit,
        velocity=velocity,
        seed=data["seed"],
        **options,
    )
    if setup.n_steps > MAX_SAMPLES:
        raise InputError(
            f"duration = {data['duration']!r} s is {setup.n_steps} samples at the device's sample "
            f"time {device.sample_time:g} s; at most {MAX_SAMPLES} samples"
        )
    if intent.release_time is not None and intent.release_time >= setup.duration:
        raise InputError(
            f"human.release_time = {human['release_time']!r} s must be before the end of the run "
            f"(duration = {setup.duration:g} s)"
        )
    _check_start(scene, setup.start)
    after, window = _verdict(data.get("verdict", {}), intent, setup)
    return Scenario(
        setup=setup,
        gains=gains,
        verdict_after=after,
        verdict_window=window,
        name=name,
        source=source,
        device_file=device_file,
    )


def write_log_csv(result: Result, path, trial: int = 0) -> None:
    """Write one trial's log as CSV: a header ``t_s,<Result.column_names()>``, one row a sample.

    The one writer of the package (:func:`hapticlib.io.logs.write_csv`): fixed format, written
    atomically, an existing file keeps its permissions.

    Raises
    ------
    OSError
        If the file cannot be written; the message names ``path``.
    """
    _checks.instance("result", result, Result)
    trial = _checks.integer(
        "trial",
        trial,
        f"a trial of the run, 0 to {result.log.shape[0] - 1}",
        low=0,
        high=result.log.shape[0] - 1,
    )
    write_csv(path, ["t_s", *result.column_names()], np.column_stack([result.t, result.log[trial]]))
