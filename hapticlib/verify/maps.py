"""The stable region of the design plane: every coupling of a grid verified in the exact loop.

:func:`stable_map` answers, for each coupling of a grid (``k_c`` by ``b_c`` on the impedance
display; ``m_c`` by ``b_c``, or by the ratio ``b_c/m_c``, on the admittance display), the question
:func:`~hapticlib.verify.search.verify` answers for one: is the exact sampled loop stable against
every termination of the family (its grid of grasps and environments, then the continuous
refinement from its worst points)? Each point is verified as ``verify`` would, with the loop's
latency, velocity filter and actuator lag; a point's verdict is never taken from its
neighbours.

**Cost, and what is shared.** A verification is a few thousand eigenvalue problems (about 0.1 s
on the HBFD); a point its neighbour's counterexample already breaks needs one. So each row of
the grid (one ``b_c``, or one ratio) is verified from its likely-stable end (small ``k_c``,
large ``m_c``) on: the first unstable point's verification gives a termination that makes the
loop unstable there, which is then tried, in one batch of eigenvalues, on every point of the
row not yet verified (a point it breaks is unstable: the termination is its counterexample)
and on every point already found stable (a point it breaks is unstable after all: the search
of its own verification missed it). A row is computed alone, from nothing, so the map is the
same whether its rows run one after the other or on several cores (``jobs``), in any order.

**The radius** of each point (:attr:`StableMap.radius`) is the largest spectral radius found
for it: over its own verification and the row's counterexamples (below 1: stable), or, for a
point a counterexample broke before it was verified, over the counterexamples tried on it (at
least 1). :attr:`StableMap.evidence` says which: ``"search"`` or ``"counterexample"``.

A map is a falsification search point by point, as ``verify`` is: a point it calls stable
survived every termination tried, not every passive one.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..design.couplings import PDController
from ..design.network import NETWORKS, network
from ..design.velocity import VelocityFilter, velocity_filter
from ..errors import InputError
from ..units import number
from .latencies import Latency
from .loop import lag_seconds, latency
from .search import DEFAULT_FAMILY, Family, _grid_plant, _Loops, _search, check_exact_size

__all__ = [
    "StableMap",
    "stable_map",
    "default_jobs",
    "map_columns",
    "map_rows",
    "maps_dict",
    "maps_summary",
    "MAX_MAP_POINTS",
    "GAIN_NAMES",
]

#: The most couplings one map verifies (a 40 x 40 map is 1600).
MAX_MAP_POINTS = 40_000
#: What the map's first axis is, per display: ``(name, column, unit)``.
GAIN_NAMES = {
    d: (net.gain_names[0], net.gain_keys[0], net.gain_units[0]) for d, net in NETWORKS.items()
}


@dataclass(frozen=True)
class StableMap:
    """A verified map of the design plane (:func:`stable_map`).

    Attributes
    ----------
    display : str
    gains : ndarray, shape (n1,)
        The first axis: ``k_c`` (N/m, impedance display) or ``m_c`` (kg, admittance display),
        increasing.
    second : ndarray, shape (n2,)
        The second axis: ``b_c`` (N·s/m), or the ratio ``b_c/m_c`` (1/s) where ``ratio``.
    ratio : bool
        Whether the second axis is the ratio ``b_c/m_c`` (admittance display).
    radius : ndarray, shape (n2, n1)
        The largest spectral radius found for each coupling (module docstring).
    stable : ndarray of bool, shape (n2, n1)
    evidence : ndarray of str, shape (n2, n1)
        ``"search"`` (the point's own verification decided) or ``"counterexample"`` (a
        termination found at another point of its row makes it unstable).
    delay : Latency
    velocity : VelocityFilter
    actuator_lag : float
        s.
    family : str
        The family of terminations (:meth:`~hapticlib.verify.search.Family.describe`).
    checked : int
        Loops evaluated in all.
    """

    display: str
    gains: np.ndarray
    second: np.ndarray
    ratio: bool
    radius: np.ndarray
    stable: np.ndarray
    evidence: np.ndarray
    delay: Latency
    velocity: VelocityFilter
    actuator_lag: float
    family: str
    checked: int

    @property
    def b_c(self) -> np.ndarray:
        """``b_c`` (N·s/m) of every point, ``(n2, n1)``."""
        if self.ratio:
            return self.second[:, None] * self.gains[None, :]
        return np.broadcast_to(self.second[:, None], self.radius.shape)

    def boundary(self) -> np.ndarray:
        """For each row (``b_c``, or ratio), the largest stable ``k_c`` (impedance display) or the
        smallest stable ``m_c`` (admittance display) of the grid, ``(n2,)``; ``nan`` where no
        point of the row is stable."""
        pick = np.where(self.stable, self.gains[None, :], np.nan)
        with np.errstate(all="ignore"):
            if not self.stable.any():
                return np.full(self.second.shape, np.nan)
            rows = np.nanmax if network(self.display).designs_largest else np.nanmin
            out = np.full(self.second.shape, np.nan)
            has = self.stable.any(axis=1)
            out[has] = rows(pick[has], axis=1)
        return out

    def label(self) -> str:
        """The loop's configuration in one phrase (the map's legend)."""
        parts = [self.velocity.text()]
        if self.delay.total:
            parts.append(f"latency {self.delay.describe()}")
        if self.actuator_lag:
            parts.append(f"actuator lag {self.actuator_lag * 1e3:g} ms")
        return ", ".join(parts)

    def summary(self) -> str:
        """The map in one line: its loop, how many points are stable, its boundary by row."""
        from .summaries import map_line

        return map_line(self)

    def to_dict(self) -> dict:
        """The map's JSON (:data:`hapticlib.io.json_fields.JSON_FIELDS`): its loop, how many points
        are stable, and its boundary row by row (null where no point of the row is stable)."""
        net = network(self.display)
        name, key = net.gain_names[0], net.gain_keys[0]
        edge = f"{name}_{'max' if net.designs_largest else 'min'}{key[len(name) :]}"  # k_c_max_Npm
        row = "ratio_per_s" if self.ratio else net.gain_keys[1]
        return {
            "velocity": self.velocity.text(),
            "delay": self.delay.as_dict(),
            "actuator_lag_s": self.actuator_lag,
            "stable_points": int(self.stable.sum()),
            "checked": self.checked,
            "boundary": [
                {row: float(s), edge: None if np.isnan(x) else float(x)}
                for s, x in zip(self.second, self.boundary(), strict=True)
            ],
        }


def _axis(name: str, values, unit: str, *, positive: bool) -> np.ndarray:
    v = _checks.array(name, np.atleast_1d(np.asarray(values, dtype=float)), dtype=float)
    if v.ndim != 1 or v.size == 0:
        raise InputError(f"{name} must be a 1-D array of at least one value ({unit}), got {v!r}")
    if np.any(v < 0) or (positive and np.any(v == 0)):
        what = "positive" if positive else "non-negative"
        raise InputError(f"{name} must be {what} ({unit}), got {float(v.min())!r}")
    if v.size > 1 and not np.all(np.diff(v) > 0):
        raise InputError(f"{name} must be strictly increasing ({unit}), got {v.tolist()!r}")
    return v


def _couplings(display, gains, second, ratio):
    """The row's couplings (their own checks), ``[row][point]``."""
    net, out = network(display), []
    for s in second:
        row = []
        for g in gains:
            try:
                row.append(net(float(g), float(s * g if ratio else s)))
            except InputError as exc:
                first, b = net.gain_names[0], float(s * g if ratio else s)
                raise InputError(
                    f"the map's grid holds {first} = {number(float(g))} and b_c = {number(b)} "
                    f"together, which is no coupling ({exc}): start the {first} or the b_c axis "
                    "above 0"
                ) from None
        out.append(row)
    return out


def _values(term, n: int) -> dict:
    """A termination's parameters repeated ``n`` times (the batch of a row's points)."""
    out = {
        "mass": np.full(n, term.mass),
        "damping": np.full(n, term.damping),
        "stiffness": np.full(n, term.stiffness),
    }
    if term.environment == "wall":
        out["k_wall"] = np.full(n, term.k_wall)
    elif term.environment == "object":
        out["m_o"], out["k_o"] = np.full(n, term.m_o), np.full(n, term.k_o)
    return out


def _row(device, display, couplings, controller, lat, vf, lag, family):
    """One row of the map (module docstring): ``(radius, stable, evidence, checked)``."""
    n = len(couplings)
    cache = {}
    probe = _Loops(device, display, couplings[0], controller, lat, vf, lag, cache)
    grid = _grid_plant(probe, family)
    radius = np.full(n, -np.inf)
    stable = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    evidence = np.array(["search"] * n, dtype=object)
    checked = 0
    # likely stable first: the softest spring, the heaviest mass
    order = range(n) if network(display).designs_largest else range(n - 1, -1, -1)
    for i in order:
        if done[i]:
            continue
        loops = _Loops(device, display, couplings[i], controller, lat, vf, lag, cache)
        v = _search(loops, family, grid)
        checked += loops.checked
        radius[i] = max(radius[i], v.worst_radius)
        done[i] = True
        stable[i] = v.stable
        if v.stable:
            continue
        # its counterexample, on every point not yet verified and every point found stable
        rest = np.flatnonzero(~done | stable)
        if rest.size == 0:
            continue
        g = np.array([couplings[j].gains for j in rest])
        r = probe.radii(v.worst.environment, _values(v.worst, rest.size), gains=(g[:, 0], g[:, 1]))
        radius[rest] = np.maximum(radius[rest], r)
        broken = rest[r >= 1.0]
        done[broken] = True
        stable[broken] = False
        evidence[broken] = "counterexample"
    return radius, stable, evidence, checked + probe.checked


def _row_job(args):
    return _row(*args)


def stable_map(
    device,
    display: str,
    gains,
    second,
    *,
    ratio: bool = False,
    controller: PDController | None = None,
    delay=0.0,
    velocity=None,
    actuator_lag=0.0,
    family: Family = DEFAULT_FAMILY,
    jobs: int = 1,
) -> StableMap:
    """Verify every coupling of a grid of the design plane in the exact loop (module docstring).

    Parameters
    ----------
    device : Device
        A chain (:func:`~hapticlib.verify.search.check_exact_size`).
    display : {"impedance", "admittance"}
    gains : array_like, shape (n1,)
        ``k_c`` (N/m) or ``m_c`` (kg), strictly increasing.
    second : array_like, shape (n2,)
        ``b_c`` (N·s/m), strictly increasing; with ``ratio`` (admittance display) the ratio
        ``b_c/m_c`` (1/s).
    controller : PDController
        The admittance display's PD loop.
    delay, velocity, actuator_lag, family
        As :func:`~hapticlib.verify.search.verify`.
    jobs : int
        Processes to verify the rows in (1: this one); the map does not depend on it.
    """
    from ..model.device import Device

    _checks.instance("device", device, Device)
    net = network(display)
    _checks.instance("family", family, Family)
    ratio = _checks.flag("ratio", ratio)
    if ratio and not net.needs_controller:
        raise InputError("ratio: the axis b_c/m_c belongs to the admittance display's map")
    if net.needs_controller:
        _checks.instance("controller", controller, PDController)
    name, _, unit = GAIN_NAMES[display]
    # a coupling mass and its damper are positive; a spring or a damper may be 0
    positive = not net.designs_largest
    gains = _axis(name, gains, unit, positive=positive)
    second = _axis(
        "ratio" if ratio else "b_c", second, "1/s" if ratio else "N·s/m", positive=positive
    )
    if gains.size * second.size > MAX_MAP_POINTS:
        raise InputError(
            f"the map has {gains.size} x {second.size} = {gains.size * second.size} couplings, "
            f"at most {MAX_MAP_POINTS}: use fewer points on an axis"
        )
    jobs = _checks.integer("jobs", jobs, "a positive number of processes", low=1, high=256)
    lat = latency(delay)
    vf = velocity_filter(velocity)
    vf.coefficients(device.sample_time)
    lag = lag_seconds(actuator_lag)
    check_exact_size(device, vf)
    rows = _couplings(display, gains, second, ratio)
    tasks = [(device, display, row, controller, lat, vf, lag, family) for row in rows]
    jobs = min(jobs, len(tasks))
    if jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # fresh interpreters: a forked one would inherit the caller's threads (numba's, BLAS's)
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as ex:
            results = list(ex.map(_row_job, tasks))  # a row a task: rows differ in cost
    else:
        results = [_row(*t) for t in tasks]
    radius = np.array([r[0] for r in results])
    return StableMap(
        display=display,
        gains=gains,
        second=second,
        ratio=ratio,
        radius=radius,
        stable=np.array([r[1] for r in results]),
        evidence=np.array([r[2] for r in results], dtype=object),
        delay=lat,
        velocity=vf,
        actuator_lag=lag,
        family=family.describe(),
        checked=int(sum(r[3] for r in results)),
    )


def default_jobs() -> int:
    """The processes a map uses by default: the CPUs this process may run on, at most 8."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(8, n))


def map_columns(maps) -> list:
    """The CSV columns of :func:`map_rows` (``--help`` lists them with their units)."""
    first = maps[0]
    gain = network(first.display).gain_keys[0]
    return (
        [gain, "b_c_Nspm"]
        + (["ratio_per_s"] if first.ratio else [])
        + [
            "worst_radius",
            "stable",
            "evidence",
            "velocity_filter",
            "velocity_cutoff_hz",
            "velocity_samples",
            "delay_actuator_samples",
            "delay_environment_samples",
            "actuator_lag_s",
        ]
    )


def map_rows(maps) -> list:
    """One row per coupling and map (:class:`~hapticlib.verify.maps.StableMap`), each row of a map
    (its second axis) in turn, its first axis increasing."""
    nan = float("nan")
    rows = []
    for m in maps:
        vf = m.velocity
        tail = [
            vf.kind,
            nan if vf.cutoff_hz is None else vf.cutoff_hz,
            nan if vf.samples is None else float(vf.samples),
            m.delay.actuator,
            float(m.delay.environment),
            m.actuator_lag,
        ]
        bc = m.b_c
        for j, s in enumerate(m.second):
            for i, g in enumerate(m.gains):
                rows.append(
                    [g, bc[j, i]]
                    + ([s] if m.ratio else [])
                    + [m.radius[j, i], float(m.stable[j, i]), str(m.evidence[j, i])]
                    + tail
                )
    return rows


def maps_dict(maps, device_name: str, out, png, seconds: float) -> dict:
    """The maps of one run as JSON (``map --json``): the device, where they were written, how long
    they took, the CSV's columns (:func:`map_columns`) and each map's
    :meth:`~StableMap.to_dict`."""
    first = maps[0]
    info = {"device": device_name, "display": first.display, "out": out, "png": png}
    info.update(seconds=seconds, points=int(first.radius.size), family=first.family)
    info.update(columns=map_columns(maps), maps=[m.to_dict() for m in maps])
    return info


def maps_summary(maps, device_name: str, out, png, seconds: float) -> str:
    """The maps of one run as text (``map``): what was written, each map's
    :meth:`~StableMap.summary`, and what a map is."""
    first = maps[0]
    head = (
        f"{device_name}: {first.display} display, {first.radius.size} couplings a map, each "
        f"verified in the exact sampled loop ({len(maps)} map{'s' * (len(maps) != 1)}, "
        f"{seconds:.1f} s); written to {out}" + (f" and {png}" if png else "")
    )
    end = "a search of passive terminations at each coupling (hapticlib.verify.maps), not a proof"
    return "\n".join([head, *(m.summary() for m in maps), end])
