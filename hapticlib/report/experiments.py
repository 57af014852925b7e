"""The experiments of section VI, run on a simulated stand-in for the HBFD, and their logs.

**The stand-in.** The paper's experiments ran on the real HBFD. Ours run on
:mod:`hapticlib.simulator` with a "true" device that differs from the nominal design model
exactly in the ways the paper names as causes of the mismatch between its numbers and its
experiments (section VI), with values fixed here before any result was seen and not tuned:

* rigid-body damping ``b4 = 1.2 N·s/m``, the paper's hindsight value, against the design
  model's nominal 5.0 N·s/m;
* Coulomb friction of ``1.0 N`` at the actuator mass (the paper says Coulomb friction is
  present but gives no value; 1 N is 1 % of the HBFD's 100 N continuous force, an assumption);
* encoder quantization 0.015 mm with first-difference velocity, load-cell quantization
  0.05 N (section V);
* the one-sample implementation delay of explicit (sequential) integration (section VI);
* a finite human grasp (:mod:`hapticlib.human` presets).

**Experiments** (each a set of logs under ``data/experiments``):

* impedance display, worst case (rigid slot that keeps ``O_e`` engaged, a firm push, then the
  operator releases the handle), penalty and constraint environments: a sweep of
  ``k_c`` at ``b_c = 100 N·s/m`` and traces of ``k_c1 = 110`` and ``k_c2 = 50 kN/m``;
* admittance display, worst case (rigid grasp, free motion), both environments: a sweep along
  ``b_c/m_c = 50 1/s`` and traces of ``(31 kg, 1550)``, ``(8 kg, 400)`` and an unstable pair;
  the smallest stable pair for each grasp preset;
* stability maps over ``(k_c, b_c)`` and ``(m_c, b_c)``;
* the causes of the gap: every combination of the four differences above switched on or off,
  and the results versus the assumed Coulomb friction;
* exploration runs on a 2-D scene for each of the four architectures.

Each experiment returns its logs as :class:`Log` records; :mod:`hapticlib.report.regenerate`
writes them with their provenance (``python -m hapticlib experiments regenerate``; ``--check``
recomputes them and compares the bytes with the stored files).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import paper
from ..design.couplings import PDController
from ..model.device import Device, hbfd
from ..sim.environment import ConvexPolygon, Disk, HalfPlane, Scene
from ..sim.human import GRASPS, Grasp, Intent
from ..sim.simulator import CHANNELS, Setup, simulate
from ..sim.verdict import stability_verdict

__all__ = [
    "TRUE_GROUND_DAMPING",
    "COULOMB",
    "SEED",
    "Log",
    "true_device",
    "design_device",
    "impedance_worst_case",
    "admittance_worst_case",
    "KC_SWEEP",
    "MC_SWEEP",
    "largest_stable",
    "smallest_stable",
    "EXPERIMENTS",
]

TRUE_GROUND_DAMPING = paper.B4_HINDSIGHT.value  # N·s/m, the paper's hindsight b4
COULOMB = 1.0  # N at the actuator mass: an assumption (the paper gives no value)
SEED = 1998
RADIUS = 0.005  # m, O_e
B_C_IMPEDANCE = paper.BC1.value  # N·s/m, both of the paper's impedance couplings
RATIO = paper.BC1_ADMITTANCE.value / paper.MC1.value  # 1/s, b_c/m_c of both of the paper's admittance couplings
PD = PDController(paper.KP.value, paper.KD.value)
KC_SWEEP = np.arange(10e3, 400e3 + 1.0, 5e3)  # N/m
MC_SWEEP = np.arange(0.5, 20.0 + 1e-9, 0.5)  # kg
FRICTION_LEVELS = (0.0, 0.05, 0.1, 0.2, 0.5, 1.0)  # N
PUSH_DEPTHS = (0.002, 0.005, 0.01, 0.02, 0.04)  # m of hand set-point into the wall (rigid grasp: 6 to 120 N)
DURATION = 3.0  # s
EVENT = 0.5  # s: release (impedance) or end of the push (admittance)


def true_device() -> Device:
    """The simulated HBFD: the paper's model with its hindsight rigid-body damping."""
    return hbfd(ground_damping=TRUE_GROUND_DAMPING).replace(name=f"HBFD stand-in (b4 = {TRUE_GROUND_DAMPING:g} N·s/m)")


def design_device() -> Device:
    """The nominal design model of section V (b4 = 5.0 N·s/m)."""
    return hbfd()


def slot_scene() -> Scene:
    """A rigid slot exactly one ``O_e`` diameter wide: the object stays engaged after release."""
    return Scene(objects=(HalfPlane((RADIUS, 0.0), (-1.0, 0.0)), HalfPlane((-RADIUS, 0.0), (1.0, 0.0))), radius=RADIUS)


def free_scene() -> Scene:
    """Objects far from the hand's path: free motion."""
    return Scene(objects=(Disk((0.15, 0.15), 0.02),), radius=RADIUS)


def impedance_worst_case(environment: str, push: float | None = None, **changes) -> Setup:
    """Rigid constraint, a push into the slot, release at 0.5 s (section VI).

    The operator presses with the ``rigid`` grasp, its set-point ``push`` metres into the wall
    (about ``k_H * push`` newtons), and lets go: hands-off, with the object still engaged in the
    slot. How hard the operator pushed matters on the stand-in (its friction absorbs a small
    release transient), so :func:`exp_impedance` sweeps ``push`` over :data:`PUSH_DEPTHS`; the
    default is the hardest push of that sweep (40 mm, about 120 N), which is also the worst.
    """
    if push is None:
        push = PUSH_DEPTHS[-1]
    base = dict(device=true_device(), display="impedance", environment=environment, scene=slot_scene(),
                grasp=GRASPS["rigid"], after_release=GRASPS["hands_off"],
                intent=Intent(waypoints=((0.0, 0.0, 0.0), (0.2, push, 0.0)), release_time=EVENT),
                duration=DURATION, delay=True, coulomb=COULOMB, seed=SEED)
    base.update(changes)
    return Setup(**base)


def admittance_worst_case(environment: str, **changes) -> Setup:
    """Rigid grasp, free motion: a 5 mm push over 0.3 s, then hold (section VI)."""
    base = dict(device=true_device(), display="admittance", environment=environment, scene=free_scene(),
                grasp=GRASPS["rigid"], intent=Intent(waypoints=((0.0, 0.0, 0.0), (0.3, 0.005, 0.0))),
                duration=DURATION, controller=PD, delay=True, coulomb=COULOMB, seed=SEED)
    base.update(changes)
    return Setup(**base)


def largest_stable(values, stable) -> float:
    """Largest swept value below the first unstable one (``nan`` if the first is unstable)."""
    stable = np.asarray(stable, dtype=bool)
    if stable.all():
        return float(values[-1])
    i = int(np.argmin(stable))
    return float(values[i - 1]) if i > 0 else math.nan


def smallest_stable(values, stable) -> float:
    """Smallest swept value above the last unstable one (``nan`` if the last is unstable)."""
    stable = np.asarray(stable, dtype=bool)
    if stable.all():
        return float(values[0])
    i = len(stable) - 1 - int(np.argmin(stable[::-1]))
    return float(values[i + 1]) if i + 1 < len(values) else math.nan


@dataclass(frozen=True)
class Log:
    """One log of an experiment: a table and what produced it.

    Attributes
    ----------
    columns : list of str
        Column names with SI units.
    rows : ndarray, shape ``(n, len(columns))``
    description : str
        One sentence: what the rows are.
    setup : Setup or None
        The simulation set-up (every parameter goes into the sidecar).
    extra : dict
        Further provenance for the sidecar (gains of a trace, the push of a sweep, ...).
    """

    columns: list
    rows: np.ndarray
    description: str
    setup: Setup | None = None
    extra: dict = field(default_factory=dict)


TRACE_CHANNELS = [c[0] for c in CHANNELS]


def _trace(result, b, t0, t1, axes=("x",)):
    T = result.setup.device.sample_time
    k0, k1 = int(round(t0 / T)), int(round(t1 / T))
    cols = ["t_s"]
    data = [result.t[k0:k1]]
    for name, unit, _ in CHANNELS:
        for ax in axes:
            cols.append(f"{name}_{ax}_{unit.replace('/', 'per')}")
            data.append(result.channel(name, ax)[b, k0:k1])
    return cols, np.column_stack(data)


DIVERGED = 1.0  # m: amplitudes at or above this are stored as 1.0 ("diverged")


def _amp(v) -> float:
    """Amplitude rounded to the nanometre (below that it is rounding noise, which differs from
    one floating-point library to the next) and capped at 1 m: the model has no actuator
    saturation, so a diverging run's amplitude means nothing physical and its digits depend on
    rounding; 1.0 in a log means "diverged"."""
    if not math.isfinite(v.amplitude) or v.amplitude >= DIVERGED:
        return DIVERGED
    return float(np.round(v.amplitude * 1e9) / 1e9)


def _growth(v) -> float:
    """Growth ratio, 4 digits, only where both amplitudes are between a nanometre and 1 m (else nan)."""
    if v.early < 1e-9 or v.amplitude < 1e-9 or v.amplitude >= DIVERGED or not math.isfinite(v.growth):
        return math.nan
    return float(f"{v.growth:.4g}")


def _sweep_rows(result, verdicts, first, second):
    rows = [[g[0], g[1], float(v.stable), _amp(v), _growth(v)] for g, v in zip(result.gains, verdicts)]
    return [first, second, "stable", "amplitude_m", "growth"], np.array(rows, dtype=float)


def _kc_sweep(setup):
    return stability_verdict(simulate(setup, np.c_[KC_SWEEP, np.full(KC_SWEEP.size, B_C_IMPEDANCE)], progress=False),
                             after=EVENT)


def exp_impedance():
    out = {}
    rows = []
    worst = {}
    for j, env in enumerate(("impedance", "admittance")):
        best = None
        for depth in PUSH_DEPTHS:
            kc = largest_stable(KC_SWEEP, [x.stable for x in _kc_sweep(impedance_worst_case(env, push=depth))])
            rows.append([depth, GRASPS["rigid"].stiffness * depth, j, kc])
            if best is None or kc < best[1]:
                best = (depth, kc)
        worst[env] = best[0]
    out["impedance_push.csv"] = Log(
        ["push_depth_m", "push_force_N", "environment_index", "kc_largest_stable_Npm"], np.array(rows, dtype=float),
        "impedance display, worst case: largest stable k_c (b_c = 100 N*s/m) versus how hard the operator pushed before "
        "letting go (rigid grasp, set-point push_depth into the wall, nominal force k_H * depth); environment 0 = penalty, "
        "1 = constraint", impedance_worst_case("impedance"), {"push_depths_m": list(PUSH_DEPTHS)})
    for env, tag in (("impedance", "penalty"), ("admittance", "constraint")):
        s = impedance_worst_case(env, push=worst[env])
        res = simulate(s, np.c_[KC_SWEEP, np.full(KC_SWEEP.size, B_C_IMPEDANCE)], progress=False)
        v = stability_verdict(res, after=EVENT)
        cols, rows = _sweep_rows(res, v, "k_c_Npm", "b_c_Nspm")
        out[f"impedance_sweep_{tag}.csv"] = Log(cols, rows, f"impedance display, worst case, {env} environment, at the worst "
                                             f"push ({worst[env] * 1e3:g} mm): sweep of k_c at b_c = {B_C_IMPEDANCE:g} N*s/m, "
                                             "one row per trial", s, {"push_depth_m": worst[env]})
        tr = simulate(s, [[110e3, B_C_IMPEDANCE], [50e3, B_C_IMPEDANCE]], progress=False)
        for b, kc in ((0, 110), (1, 50)):
            cols, rows = _trace(tr, b, 0.3, 1.5)
            out[f"impedance_trace_{tag}_kc{kc}.csv"] = Log(
                cols, rows, f"impedance display, worst case, {env} environment, k_c = {kc} kN/m, b_c = 100 N*s/m, push "
                f"{worst[env] * 1e3:g} mm: x-axis signals from 0.3 s to 1.5 s (release at 0.5 s), every sample; the y axis "
                "stays at rest", s, {"gains": [kc * 1e3, B_C_IMPEDANCE], "push_depth_m": worst[env]})
    return out


def exp_admittance():
    out = {}
    for env, tag in (("impedance", "penalty"), ("admittance", "constraint")):
        s = admittance_worst_case(env)
        res = simulate(s, np.c_[MC_SWEEP, RATIO * MC_SWEEP], progress=False)
        v = stability_verdict(res, after=EVENT)
        cols, rows = _sweep_rows(res, v, "m_c_kg", "b_c_Nspm")
        out[f"admittance_sweep_{tag}.csv"] = Log(cols, rows, f"admittance display, worst case, {env} environment: "
                                              f"sweep of m_c along b_c/m_c = {RATIO:g} 1/s, one row per trial", s, {})
        tr = simulate(s, [[31.0, 1550.0], [8.0, 400.0], [4.0, 200.0]], progress=False)
        for b, mc in ((0, 31), (1, 8), (2, 4)):
            cols, rows = _trace(tr, b, 0.0, 1.2)
            out[f"admittance_trace_{tag}_mc{mc}.csv"] = Log(
                cols, rows, f"admittance display, worst case, {env} environment, m_c = {mc} kg, b_c = {RATIO * mc:g} N*s/m: "
                "x-axis signals from 0 to 1.2 s, every sample", s, {"gains": [float(mc), RATIO * mc]})
    grasps = [("loose", GRASPS["loose"]), ("rigid", GRASPS["rigid"]),
              ("rigid_x3", Grasp(GRASPS["rigid"].mass, 3 * GRASPS["rigid"].damping, 3 * GRASPS["rigid"].stiffness, "rigid_x3")),
              ("rigid_x10", Grasp(GRASPS["rigid"].mass, 10 * GRASPS["rigid"].damping, 10 * GRASPS["rigid"].stiffness, "rigid_x10"))]
    rows = []
    for i, (name, g) in enumerate(grasps):
        for j, env in enumerate(("impedance", "admittance")):
            s = admittance_worst_case(env, grasp=g)
            v = stability_verdict(simulate(s, np.c_[MC_SWEEP, RATIO * MC_SWEEP], progress=False), after=EVENT)
            rows.append([i, j, g.mass, g.damping, g.stiffness, smallest_stable(MC_SWEEP, [x.stable for x in v])])
    out["admittance_grasp.csv"] = Log(
        ["grasp_index", "environment_index", "grasp_mass_kg", "grasp_damping_Nspm", "grasp_stiffness_Npm", "mc_smallest_stable_kg"],
        np.array(rows, dtype=float),
        "admittance display, worst case: smallest stable m_c along b_c/m_c = 50 1/s for each grasp "
        f"({', '.join(n for n, _ in grasps)}; environment 0 = penalty, 1 = constraint)",
        admittance_worst_case("impedance"), {"grasps": [n for n, _ in grasps]})
    return out


def exp_maps():
    out = {}
    kc = np.geomspace(10e3, 400e3, 24)
    bc = np.linspace(0.0, 1600.0, 17)
    K, B = np.meshgrid(kc, bc)
    s = impedance_worst_case("impedance")
    g = np.c_[K.ravel(), B.ravel()]
    g = g[g.sum(axis=1) > 0]
    v = stability_verdict(simulate(s, g, progress=False), after=EVENT)
    out["map_impedance.csv"] = Log(["k_c_Npm", "b_c_Nspm", "stable", "amplitude_m"],
                                np.array([[a, b, float(x.stable), _amp(x)] for (a, b), x in zip(g, v)]),
                                "impedance display, worst case, penalty environment: stability over (k_c, b_c)", s, {})
    for delay, name in ((True, "map_impedance_constraint.csv"), (False, "map_impedance_constraint_nodelay.csv")):
        sc = impedance_worst_case("admittance", delay=delay)
        vc = stability_verdict(simulate(sc, g, progress=False), after=EVENT)
        out[name] = Log(["k_c_Npm", "b_c_Nspm", "stable", "amplitude_m"],
                     np.array([[a, b, float(x.stable), _amp(x)] for (a, b), x in zip(g, vc)]),
                     f"impedance display, worst case, constraint environment, implementation delay {'on' if delay else 'off'}: "
                     "stability over (k_c, b_c)", sc, {})
    mc = np.geomspace(0.5, 50.0, 24)
    bca = np.geomspace(25.0, 5000.0, 17)
    M, Bm = np.meshgrid(mc, bca)
    s = admittance_worst_case("impedance")
    g = np.c_[M.ravel(), Bm.ravel()]
    v = stability_verdict(simulate(s, g, progress=False), after=EVENT)
    out["map_admittance.csv"] = Log(["m_c_kg", "b_c_Nspm", "stable", "amplitude_m"],
                                 np.array([[a, b, float(x.stable), _amp(x)] for (a, b), x in zip(g, v)]),
                                 "admittance display, worst case, penalty environment: stability over (m_c, b_c)", s, {})
    return out


def _factor_setups(make, env):
    for damping, delay, friction, quant in itertools.product((0, 1), repeat=4):
        changes = dict(device=true_device() if damping else design_device(), delay=bool(delay),
                       coulomb=COULOMB if friction else 0.0)
        if not quant:
            changes.update(encoder_resolution=0.0, force_resolution=0.0)
        yield (damping, delay, friction, quant), make(env, **changes)


def exp_causes():
    out = {}
    rows = []
    for flags, s in _factor_setups(impedance_worst_case, "impedance"):
        v = stability_verdict(simulate(s, np.c_[KC_SWEEP, np.full(KC_SWEEP.size, B_C_IMPEDANCE)], progress=False), after=EVENT)
        rows.append([*flags, largest_stable(KC_SWEEP, [x.stable for x in v])])
    out["causes_impedance.csv"] = Log(
        ["b4_hindsight", "delay", "friction", "quantization", "kc_largest_stable_Npm"], np.array(rows, dtype=float),
        "impedance display, worst case, penalty environment: largest stable k_c (b_c = 100 N*s/m) with each difference "
        "between the stand-in and the design model switched off (0) or on (1); b4_hindsight 0 = 5.0, 1 = 1.2 N*s/m",
        impedance_worst_case("impedance"), {})
    rows = []
    for flags, s in _factor_setups(admittance_worst_case, "impedance"):
        v = stability_verdict(simulate(s, np.c_[MC_SWEEP, RATIO * MC_SWEEP], progress=False), after=EVENT)
        rows.append([*flags, smallest_stable(MC_SWEEP, [x.stable for x in v])])
    out["causes_admittance.csv"] = Log(
        ["b4_hindsight", "delay", "friction", "quantization", "mc_smallest_stable_kg"], np.array(rows, dtype=float),
        "admittance display, worst case, penalty environment: smallest stable m_c (b_c/m_c = 50 1/s) with each difference "
        "switched off (0) or on (1)", admittance_worst_case("impedance"), {})
    rows = []
    for fc in FRICTION_LEVELS:
        vi = stability_verdict(simulate(impedance_worst_case("impedance", coulomb=fc),
                                        np.c_[KC_SWEEP, np.full(KC_SWEEP.size, B_C_IMPEDANCE)], progress=False), after=EVENT)
        va = stability_verdict(simulate(admittance_worst_case("impedance", coulomb=fc),
                                        np.c_[MC_SWEEP, RATIO * MC_SWEEP], progress=False), after=EVENT)
        rows.append([fc, largest_stable(KC_SWEEP, [x.stable for x in vi]), smallest_stable(MC_SWEEP, [x.stable for x in va])])
    out["friction_sensitivity.csv"] = Log(
        ["coulomb_N", "kc_largest_stable_Npm", "mc_smallest_stable_kg"], np.array(rows, dtype=float),
        "worst cases of both displays (penalty environment) with every other difference of the stand-in on, versus the "
        "Coulomb friction at the actuator", impedance_worst_case("impedance"), {})
    return out


def exploration_scene() -> Scene:
    """Objects of several shapes and orientations: a tilted wall, a disk, a triangle, a corner."""
    tilt = math.radians(20.0)
    return Scene(objects=(
        HalfPlane((0.0, -0.02), (-math.sin(tilt), math.cos(tilt))),      # floor tilted by 20 degrees
        HalfPlane((0.08, 0.0), (-1.0, 0.0)),                              # a wall: with the floor, a corner
        Disk((0.03, 0.035), 0.012),
        ConvexPolygon(((-0.06, 0.0), (-0.03, 0.0), (-0.045, 0.03))),
    ), radius=RADIUS)


EXPLORATION_INTENT = Intent(waypoints=(
    (0.0, 0.0, 0.0), (0.5, 0.0, -0.03), (2.0, 0.07, -0.01), (2.8, 0.1, 0.02), (3.6, 0.03, 0.06),
    (4.4, -0.04, 0.02), (5.0, -0.045, 0.035)))


EXPLORATION_GAINS = {"impedance": [50e3, 100.0], "admittance": [31.0, 1550.0]}


def exploration_setup(display: str, environment: str) -> Setup:
    """The exploration run of one architecture: rigid grasp, the scripted path of
    :data:`EXPLORATION_INTENT` over :func:`exploration_scene`."""
    return Setup(device=true_device(), display=display, environment=environment, scene=exploration_scene(),
                 grasp=GRASPS["rigid"], intent=EXPLORATION_INTENT, duration=5.5,
                 controller=PD if display == "admittance" else None, delay=True, coulomb=COULOMB, seed=SEED)


def exp_exploration():
    out = {}
    for display in ("impedance", "admittance"):
        for env in ("impedance", "admittance"):
            s = exploration_setup(display, env)
            gains = EXPLORATION_GAINS[display]
            res = simulate(s, gains, progress=False)
            step = 10  # every 10th sample (100 Hz): enough for a planar trajectory
            keep = slice(0, None, step)
            cols = ["t_s", "x_h_x_m", "x_h_y_m", "x_e_x_m", "x_e_y_m", "x_sp_x_m", "x_sp_y_m", "f_w_x_N", "f_w_y_N"]
            data = np.column_stack([res.t[keep]] + [res.channel(n, a)[0, keep] for n in ("x_h", "x_e", "x_sp", "f_w") for a in "xy"])
            out[f"exploration_{display}_display_{env}_env.csv"] = Log(
                cols, data, f"{display} display, {env} environment, exploration of the 2-D scene with a rigid grasp; "
                "every 10th sample (100 Hz)", s, {"gains": list(gains)})
    return out


def exp_exact():
    """The exact sampled loop's maps and the verified designs (:mod:`hapticlib.report.exact_analysis`)."""
    from .exact_analysis import exp_exact as run

    return run()


EXPERIMENTS = {
    "impedance": exp_impedance,
    "admittance": exp_admittance,
    "maps": exp_maps,
    "causes": exp_causes,
    "exploration": exp_exploration,
    "exact": exp_exact,
}
