"""Energy at a port of the haptic loop: the passivity observer on a log, and the passivity bounds
of a sampled virtual wall.

**The observer.** A zero-order hold applies the force ``f(j)`` over the sample that *starts* at
``j``; the work it does there is ``f(j) (x(j+1) - x(j))``. So the energy that has flowed *into* a
port by sample ``k`` is

    E(k) = sum_{j < k} f(j) . (x(j+1) - x(j)),

summed over the axes, with ``f`` the force that acted over each sample and ``x`` the port's
position as the controller measures it. ``E(k)`` is known at sample ``k``, one sample after the
last force in it was held: a controller can act on it (the passivity controller of
:mod:`hapticlib.sim.simulator` does). Where a latency separates the command from the force that
acts, the force is the one that acted (the controller knows what it sent and when): the
simulator logs it as ``F_act``. The port is passive over a run if ``E`` never goes below zero;
where it does, the virtual side has *generated* energy. With the position exact and the force
held, ``E`` is the port's true work at every sample; with an encoder of step ``Delta`` it is
within ``Delta/2 (|f(0)| + |f(k-1)| + sum_j |f(j) - f(j-1)|)`` of it (sum by parts;
:func:`quantization_bound`).

Pairing a force with the *previous* sample's displacement (``f(j) v(j) T`` with ``v`` the
backward difference, this module's observer until it was checked against the simulator's energy
balance) misses exactly the energy one sample of lag generates: on a growing oscillation of the
stand-in it reads +250 J absorbed where the port generated 199 J. The sampled-data passivity
literature discusses the pairing (Ryu, Kim and Hannaford 2004); this project does not hold that
paper's text, so nothing here is attributed to it beyond its subject. The identity above is the
definition of work under a zero-order hold.

Two ports are observed (:data:`PORTS`):

* ``"actuator"`` (the default): the port the coupling drives. ``F_act`` acts as ``-F_act`` on
  the device's last mass, so ``E`` is the energy that flowed from the device into the virtual
  side (the coupling and the environment). Position: the encoder's (its displacement over
  sample ``j`` is ``T v_d(j+1)``), else the true actuator position ``x_d``. The simulator's
  ground truth is ``W_act``.
* ``"human"``: the handle. ``F_meas`` (the load cell) and the handle position ``x_h``: the
  energy the device beyond the load cell absorbed through the handle. The load cell's force is
  sampled, not held, so its pairing is the trapezoid ``(f(j) + f(j+1))/2 (x(j+1) - x(j))``,
  known at ``j + 1``; it sits behind the handle's mass, so it differs from the hand's own work
  (the simulator's ``W_hum``) by the handle's kinetic energy, and the HBFD measures no handle
  position (a controller could not run this observer; the simulator can).

``eps``, the threshold below zero that counts as generated energy, is stated with every answer:
by default :data:`EPS_REL` of the energy exchanged (``sum |f . dx|``, the size of the rounding of
a log stored to 7 significant digits) and at least :data:`EPS_MIN`.

**The bounds** of a sampled virtual wall in closed form (Colgate and Schenkel 1997, Abbott and
Okamura 2005) are :mod:`hapticlib.sim.wall_bounds`'s, importable from here.

References
----------
B. Hannaford, J.-H. Ryu, "Time-domain passivity control of haptic interfaces", IEEE Trans.
Robotics and Automation 18(1), 2002 (the observer and the controller; this project does not hold
the paper's text, so its equation numbers are not cited).
J.-H. Ryu, Y. S. Kim, B. Hannaford, "Sampled- and continuous-time passivity and stability of
virtual environments", IEEE Trans. Robotics 20(4), 2004 (not held here: cited for its subject).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .. import _checks
from ..errors import InputError, InputTypeError
from ..units import number
from .port_energy import PAIRINGS, PORTS, _pair, port_work, quantization_bound, run_energy
from .wall_bounds import abbott_okamura_limit, colgate_schenkel_limit

__all__ = [
    "PORTS",
    "PAIRINGS",
    "EPS_REL",
    "EPS_MIN",
    "Observation",
    "port_work",
    "quantization_bound",
    "observe",
    "observe_table",
    "applied",
    "colgate_schenkel_limit",
    "abbott_okamura_limit",
    "run_energy",
]

#: The default threshold below zero, relative to the energy exchanged at the port.
EPS_REL = 1e-6
#: The smallest default threshold, J.
EPS_MIN = 1e-9


@dataclass(frozen=True)
class Observation:
    """The passivity observer's answer for one run at one port.

    Attributes
    ----------
    port : str
    passive : bool
        ``E`` never went below ``-eps``.
    energy_min : float
        The lowest ``E``, J (at most 0).
    t_min_s : float
        When it was reached, s.
    first_active_s : float or None
        When ``E`` first went below ``-eps``, s (``None`` if never).
    energy_final : float
        ``E`` at the end of the log, J.
    exchanged : float or None
        ``sum |f . dx|``, J: the energy that crossed the port either way (``None`` where the
        energy came from a logged ``E_obs`` column).
    eps : float
        The threshold used, J.
    force, position, pairing : str
        What was observed: the force's column (and any latency applied to it), the position's,
        and the pairing (:data:`PAIRINGS`; ``"logged"`` for a logged ``E_obs``).
    source : str
        ``"signals"`` (computed here) or ``"E_obs"`` (the simulator's observer, logged).
    from_s : float
        The time the log starts, s; a log that starts mid-run starts from its logged ``E_obs``
        where it has one (the energy before it), else from 0.
    true_final, true_min : float or None
        The simulator's ground truth (``W_act`` or ``W_hum``) at the end and its lowest, J
        (``None`` where the log holds none).
    disagreement : float or None
        ``max_k |E(k) - W(k)|`` over the log, J.
    """

    port: str
    passive: bool
    energy_min: float
    t_min_s: float
    first_active_s: float | None
    energy_final: float
    exchanged: float | None
    eps: float
    force: str = ""
    position: str = ""
    pairing: str = "held"
    source: str = "signals"
    from_s: float = 0.0
    true_final: float | None = None
    true_min: float | None = None
    disagreement: float | None = None

    def describe(self) -> str:
        since = f" from t = {number(self.from_s, 4)} s" if self.from_s > 0 else ""
        if self.passive:
            head = (
                f"passive at the {self.port} port{since}: the observed energy stays above "
                f"−{number(self.eps, 2)} J (lowest {number(self.energy_min, 3)} J)"
            )
        else:
            head = (
                f"active at the {self.port} port{since}: generated {number(-self.energy_min, 3)} "
                f"J (lowest at t = {number(self.t_min_s, 4)} s), first below "
                f"−{number(self.eps, 2)} J at t = {number(self.first_active_s, 4)} s"
            )
        if self.true_final is None:
            return head
        return (
            f"{head}; the simulator's true port work ends at {number(self.true_final, 3)} J "
            f"(lowest {number(self.true_min, 3)} J), the observer within "
            f"{number(self.disagreement, 2)} J of it"
        )

    def summary(self, path) -> str:
        """The answer for the log at ``path``, with what was observed (``observe``'s text)."""
        if self.source == "E_obs":
            how = "the simulator's observer (its E_obs column, every sample summed)"
        else:
            how = (
                f"{self.force} paired with the {self.position} position, {self.pairing}, from the "
                f"log's first sample (t = {number(self.from_s, 6)} s)"
            )
        return (
            f"{path}: {self.describe()}\n(energy into the {self.port} port: {how}; threshold eps = "
            f"{number(self.eps, 2)} J)"
        )

    def to_dict(self) -> dict:  # the JSON the command line prints (hapticlib.io.json_fields)
        return asdict(self)

    as_dict = to_dict  # the older name


def _judge(t, E, exchanged, port, eps, **what) -> Observation:
    scale = exchanged if exchanged is not None else float(np.max(np.abs(E)))
    if eps is None:
        eps = max(EPS_MIN, EPS_REL * scale)
    eps = _checks.number("eps", eps, "J", nonnegative=True)
    i = int(np.argmin(E))
    below = np.flatnonzero(-eps > E)
    return Observation(
        port=port,
        passive=bool(below.size == 0),
        energy_min=float(min(E[i], 0.0)),
        t_min_s=float(t[i]),
        first_active_s=None if below.size == 0 else float(t[below[0]]),
        energy_final=float(E[-1]),
        exchanged=exchanged,
        eps=float(eps),
        from_s=float(t[0]),
        **what,
    )


def _times(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.isfinite(t).all():
        raise InputError(
            f"t must be a finite array of at least 2 sample times, got shape {t.shape}"
        )
    dt = np.diff(t)
    if not (dt > 0).all():
        raise InputError("t must be increasing (one row per sample)")
    T = float(np.median(dt))
    if np.max(np.abs(dt - T)) > 1e-6 * T:
        raise InputError("t must be uniformly spaced: the observer needs every control sample")
    return t


def observe(
    t,
    f,
    x,
    *,
    port: str = "actuator",
    eps: float | None = None,
    pairing: str = "held",
    start: float = 0.0,
    truth=None,
) -> Observation:
    """The observer on one run (module doc).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times, s, one per control sample (uniformly spaced).
    f, x : array_like, shape (n,) or (n, axes)
        The force that acted over each sample and the port's position at each.
    port : str
        Its name (for the answer).
    eps : float, optional
        The threshold below zero that counts as generated energy, J (default: module doc).
    pairing : {"held", "trapezoid"}
    start : float
        The energy that crossed the port before ``t[0]``, J.
    truth : array_like, shape (n,), optional
        The true work at each sample (the simulator's), J: the answer reports it beside ``E``.
    """
    t = _times(t)
    p = _pair(f, x, pairing)
    if p.size + 1 != t.size:
        raise InputError(f"f and x must have one row per sample time ({t.size}), got {p.size + 1}")
    E = start + np.concatenate([[0.0], np.cumsum(p)])
    what = {"port": port, "pairing": pairing}
    if truth is not None:
        W = np.asarray(truth, dtype=float)
        if W.shape != E.shape or not np.isfinite(W).all():
            raise InputError(f"truth must be finite with shape {E.shape}, got {W.shape}")
        what.update(
            true_final=float(W[-1]),
            true_min=float(W.min()),
            disagreement=float(np.max(np.abs(E - W))),
        )
    return _judge(t, E, float(np.sum(np.abs(p))), eps=eps, **what)


def applied(f, delay: float) -> np.ndarray:
    """The force an actuator applies when it is ``delay`` samples late: over sample ``k`` (its
    mean over the sample), ``(1 - a) f(k - n) + a f(k - n - 1)`` with ``n`` and ``a`` the whole
    and fractional parts (the simulator's ``F_act``); zero before the first command."""
    delay = _checks.number("delay", delay, "samples", nonnegative=True)
    f = np.asarray(f, dtype=float)
    n, a = int(np.floor(delay)), delay - np.floor(delay)

    def shifted(m):
        out = np.zeros_like(f)
        if m < f.shape[0]:
            out[m:] = f[: f.shape[0] - m]
        return out

    return (1.0 - a) * shifted(n) + (a * shifted(n + 1) if a else 0.0)


def _axes(columns, name: str) -> list:
    """The columns of channel ``name``, one per axis (``name_x_unit``, ``name_y_unit``)."""
    return [
        c
        for c in columns
        if c.startswith(f"{name}_")
        and c[len(name) + 1 : len(name) + 2] in "xy"
        and c[len(name) + 2 : len(name) + 3] == "_"
    ]


#: What a log needs to be observed, for the one line that refuses one.
NEEDS = (
    "a time series: a t_s column, one row per control sample, and per axis a force and a "
    "position (actuator port: F_act, or F_cmd with the latency, and v_d or x_d; human port: "
    "F_meas and x_h), or a logged E_obs"
)


def _first(columns, names):
    for name in names:
        cols = _axes(columns, name)
        if cols:
            return name, cols
    return None, []


def observe_table(
    columns, rows, *, port: str | None = None, eps: float | None = None, delay: float = 0.0
) -> Observation:
    """The observer on a log table (a time series with ``t_s`` and the port's channels, as the
    simulator writes it).

    ``port``: one of :data:`PORTS`; by default the actuator port where the log has it, else the
    human port. The force is the one that acted: ``F_act`` where the log has it; in a log of
    commands only (``F_cmd``, or an older log's ``F_d``) the command ``delay`` samples late
    (:func:`applied`; 0: it acted at once). A log with ``F_act`` refuses a ``delay`` (its force
    already carries the latency). A log without a time column, without the port's channels, or
    shorter than the delay, is refused with one line naming what it needs. Where the log holds
    the simulator's ``E_obs`` but not the signals (a log of every 10th sample), that is the
    answer (``source="E_obs"``); a trace that starts mid-run starts from its first ``E_obs``.
    """
    if isinstance(columns, (str, bytes)) or not isinstance(columns, (list, tuple)):
        raise InputTypeError(
            f"columns must be a list of column names, got {type(columns).__name__}"
        )
    columns = list(columns)
    rows = _checks.array("rows", rows, dtype=float, finite=False, nonempty=False)
    if rows.ndim != 2 or rows.shape[1] != len(columns):
        raise InputError(f"rows must be (n, {len(columns)}), got shape {rows.shape}")
    if "t_s" not in columns:
        raise InputError(
            f"the log has no t_s column: it is not a time series (a sweep's log holds one row per "
            f"trial); observe needs {NEEDS}"
        )
    if rows.shape[0] < 2:
        raise InputError(f"the log has {rows.shape[0]} row(s); observe needs {NEEDS}")
    delay = _checks.number("delay", delay, "samples", nonnegative=True)
    logged = _axes(columns, "E_obs")

    def has(p):
        spec = PORTS[p]
        return bool(_first(columns, spec["forces"])[1] and _first(columns, spec["positions"])[1])

    if port is None:
        port = next((p for p in PORTS if has(p)), "actuator" if logged else None)
        if port is None:
            raise InputError(f"the log has no port to observe; observe needs {NEEDS}")
    port = _checks.choice("port", port, tuple(PORTS))
    spec = PORTS[port]
    t = rows[:, columns.index("t_s")]
    truth_cols = _axes(columns, spec["truth"])
    truth = rows[:, [columns.index(c) for c in truth_cols]].sum(axis=1) if truth_cols else None
    fname, fcols = _first(columns, spec["forces"])
    pname, pcols = _first(columns, spec["positions"])
    if delay and port != "actuator":
        raise InputError(
            "delay applies to the actuator port (the force the actuator applied), not the human "
            "port"
        )
    if delay and fname == "F_act":
        raise InputError(
            "the log holds the force the actuator applied (F_act), which already carries the "
            "latency; delay applies to a log of commands only"
        )
    if delay >= rows.shape[0] - 1:  # no command would act within the log: no evidence
        raise InputError(
            f"delay = {number(delay, 6)} samples is not shorter than the log: its {rows.shape[0]} "
            f"samples hold {rows.shape[0] - 1} sample intervals, and a command that late acts in "
            f"none of them; the delay must be below {rows.shape[0] - 1} samples"
        )
    if not fcols or not pcols:
        if delay and port == "actuator" and logged:
            raise InputError(
                "the log holds the simulator's observed energy E_obs but not the commands and "
                "the encoder, so it cannot be paired anew with a delay; delay applies to a log "
                "of commands (F_cmd) only"
            )
        if port == "actuator" and logged:  # the simulator's observer, from the run's start
            E = rows[:, [columns.index(c) for c in logged]].sum(axis=1)
            if not np.isfinite(E).all():
                raise InputError(
                    "the log's E_obs column is not finite (a run that diverged has no energy "
                    "balance)"
                )
            what = {"force": "F_act", "position": "encoder", "pairing": "logged"}
            if truth is not None:
                what.update(
                    true_final=float(truth[-1]),
                    true_min=float(truth.min()),
                    disagreement=float(np.max(np.abs(E - truth))),
                )
            return _judge(_times(t), E, None, port, eps, source="E_obs", **what)
        raise InputError(f"the log has no {port} port; observe needs {NEEDS}")
    axes = [c[len(fname) + 1] for c in fcols]
    pcols = [c for c in pcols if c[len(pname) + 1] in axes]
    if len(pcols) != len(fcols):
        raise InputError(
            f"the log's {fname} and {pname} columns are not for the same axes; observe needs "
            f"{NEEDS}"
        )
    f = rows[:, [columns.index(c) for c in fcols]]
    x = rows[:, [columns.index(c) for c in pcols]]
    T = float(_times(t)[1] - t[0])
    if pname == "v_d":  # the encoder's position, from its first difference (its start is 0)
        x = np.vstack([np.zeros((1, x.shape[1])), np.cumsum(x[1:] * T, axis=0)])
        position = "encoder (from v_d)"
    else:
        position = pname
    force = fname
    if fname != "F_act" and port == "actuator":
        f = applied(f, delay)
        force = (
            f"{fname}, {number(delay, 6)} samples late" if delay else f"{fname} (acting at once)"
        )
    start = float(rows[0, [columns.index(c) for c in logged]].sum()) if logged else 0.0
    obs = observe(t, f, x, port=port, eps=eps, pairing=spec["pairing"], start=start, truth=truth)
    return Observation(**{**obs.as_dict(), "force": force, "position": position})
