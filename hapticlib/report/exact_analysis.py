"""The book's analysis of the exact sampled loop (chapter "Beyond eq. (2)"), as logs in ``data/``.

The impedance map evaluates, for every coupling of a grid, the worst spectral radius of the
exact sampled loop over a family of passive terminations (:data:`MAP_FAMILY`, the grid part of
:func:`~hapticlib.verify.search.verify` without its refinement, on fewer environments); the
admittance curve is the smallest stable coupling mass for each grasp stiffness
(:func:`smallest_stable_mass`); both without latency and with one sample at the actuator. The
design tables run the full :func:`~hapticlib.verify.search.verify` (grid and continuous
refinement) on the designs of eqs. (9) and (21) under both discrete models and on the exact
loop's own designs (:mod:`hapticlib.verify.checked`). All on the nominal design model of the HBFD
(section V).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import paper
from .._numerics import log_bisect
from ..design.admittance import mc_bound
from ..design.couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from ..design.impedance import kc_bound
from ..model.device import hbfd
from ..verify.checked import admittance_design, impedance_design
from ..verify.loop import Latency
from ..verify.search import DEFAULT_FAMILY, STEP_MIN, Family, verify, worst_radii
from .log import Log, Tolerance
from .present import certified

__all__ = [
    "KC_MAP",
    "BC_MAP",
    "KH_MAP",
    "BC_DESIGNS",
    "smallest_stable_mass",
    "search_tolerance",
    "exp_exact",
]

KC_MAP = np.geomspace(5e3, 5e5, 11)  # N/m
BC_MAP = np.linspace(0.0, 1600.0, 9)  # N·s/m
#: The map's family: the default grid of grasps against fewer environments (the map is a picture;
#: every design the chapter states is verified with the full search).
MAP_FAMILY = Family(
    walls=(1e4, paper.K_OBJ.value),
    objects=((0.02, 1e5),),
    environments=("pinned", "wall", "free_penalty", "free_constraint", "object"),
)
#: The latency of the chapter's second column: one sample at the actuator.
ONE_SAMPLE = Latency(actuator=1.0)
KH_MAP = np.concatenate([[0.0], np.geomspace(1e1, 1e7, 19)])  # N/m, the grasp stiffness
MC_RANGE = (1.0, 200.0)  # kg: the bisection's bracket for the smallest stable m_c
BC_DESIGNS = (10.0, 50.0, 100.0, 200.0, 400.0, 800.0, 1200.0, 1500.0)  # N·s/m
#: The b_c of the exact loop's own designs (each a bisection of searches: a few seconds).
EXACT_DESIGNS = {"none": (50.0, 100.0, 400.0), "actuator_1": (100.0,)}
RATIO = paper.ADMITTANCE_RATIO  # 1/s
WMIN_ADMITTANCE = (1.0, 3.0)  # rad/s: the lowest grid frequency of an admittance design
LOG_DIGITS = 7  # the logs' %.6e
CERTIFIED_DIGITS = (
    "each design is stored, and verified, to the significant digits its rounding uncertainty "
    "certifies (hapticlib.report.present.certified): where the bound cancels at the grid's lowest "
    "frequency (the sampled model's admittance design from 1 rad/s binds there) that is fewer than "
    "the log's 7, so that the number is the same on every machine"
)


def smallest_stable_mass(device, controller, family, delay=0.0, ratio=RATIO, rtol=1e-3):
    """The smallest ``m_c`` (with ``b_c = ratio m_c``) whose worst radius over ``family`` is
    below 1.

    Bisection in log space over :data:`MC_RANGE` (a heavier series coupling is the more
    stable, which the bisection assumes and the map of the chapter shows); ``nan`` if even the
    heaviest fails, the lightest if it holds.
    """

    def stable(m):
        c = MassDamperCoupling(m, ratio * m)
        return (
            worst_radii(
                device, "admittance", [c], controller=controller, family=family, delay=delay
            )[0]
            < 1.0
        )

    lo, hi = MC_RANGE
    if not stable(hi):
        return float("nan")
    if stable(lo):
        return float(lo)
    return log_bisect(stable, lo, hi, rtol=rtol, increasing=True)


_END = (
    "where the search ends: the refinement stops at a step of STEP_MIN decades, and where the "
    "worst case is flat (near its maximum) the last comparisons are between radii that differ "
    "by less than another machine's rounding of the design, so its end point is known only to "
    "about two steps"
)
_RADIUS = (
    "the spectral radius at the search's end point: second order in the end point's uncertainty "
    "(a maximum), and an eigenvalue's rounding"
)


def search_tolerance(suffixes=("", "_delay")) -> dict:
    """The cross-platform contract of a verification's columns: the verdict (``verified``) and
    the design are identical on every machine; the worst radius, the margin and the worst
    termination are the end of a search and agree within these."""
    end = 10 ** (2 * STEP_MIN) - 1  # two steps of the refinement, relative
    tol = {}
    for s in suffixes:
        tol[f"worst_radius{s}"] = Tolerance(rel=1e-6, atol=1e-9, why=_RADIUS)
        tol[f"margin{s}"] = Tolerance(
            rel=end,
            atol=1e-9,
            why="1 - the worst radius: near 1 the radius is set by a slow passive mode whose "
            "margin is linear in the end point (at the edge of a parameter's range), so it is "
            "known as well as the end point",
        )
        tol[f"worst_grasp_mass_kg{s}"] = Tolerance(rel=end, atol=0.01, why=_END)
        tol[f"worst_grasp_damping_Nspm{s}"] = Tolerance(rel=end, atol=0.1, why=_END)
        tol[f"worst_grasp_stiffness_Npm{s}"] = Tolerance(rel=end, atol=10.0, why=_END)
    return tol


def _verdict_row(v):
    w = v.worst
    return [float(v.stable), v.worst_radius, v.margin, w.mass, w.damping, w.stiffness]


#: The columns of :func:`_verdict_row`, without latency and with one sample at the actuator.
_VERDICT_COLS = [
    f"{k}{s}"
    for s in ("", "_delay")
    for k in (
        "verified",
        "worst_radius",
        "margin",
        "worst_grasp_mass_kg",
        "worst_grasp_damping_Nspm",
        "worst_grasp_stiffness_Npm",
    )
]


def _impedance_design_rows(d) -> list:
    """The designs of eq. (9) under both models and the exact loop's own for each of
    :data:`BC_DESIGNS`, each verified without latency and with one sample at the actuator."""
    rows = []
    for b_c in BC_DESIGNS:
        for model in ("eq2", "sampled"):
            r = kc_bound(d, b_c, model=model)
            if not r.feasible:
                rows.append([b_c, model, "none", np.nan] + [np.nan] * 12)
                continue
            kc = certified(r.kc_max, r.uncertainty, most=LOG_DIGITS)
            c = SpringDamperCoupling(kc, b_c)
            rows.append(
                [b_c, model, "none", kc]
                + _verdict_row(verify(d, "impedance", c))
                + _verdict_row(verify(d, "impedance", c, delay=ONE_SAMPLE))
            )
        for lat, name in ((Latency(), "none"), (ONE_SAMPLE, "actuator_1")):
            if b_c not in EXACT_DESIGNS[name]:
                continue
            r = impedance_design(d, b_c, model="exact", delay=lat)
            c = r.coupling
            rows.append(
                [b_c, "exact", name, r.value]
                + _verdict_row(verify(d, "impedance", c))
                + _verdict_row(verify(d, "impedance", c, delay=ONE_SAMPLE))
            )
    return rows


def _admittance_design_rows(d, pd) -> list:
    """The designs of eq. (21) under both models (for each of :data:`WMIN_ADMITTANCE`) and the
    exact loop's own, each verified without latency and with one sample at the actuator."""
    rows = []
    for model in ("eq2", "sampled"):
        for wmin in WMIN_ADMITTANCE:
            r = mc_bound(d, pd, RATIO, wmin=wmin, model=model)
            mc = certified(r.mc_min, r.uncertainty, most=LOG_DIGITS)
            c = MassDamperCoupling(mc, RATIO * mc)
            rows.append(
                [model, "none", wmin, mc, r.w_bind, float(r.converged)]
                + _verdict_row(verify(d, "admittance", c, controller=pd))
                + _verdict_row(verify(d, "admittance", c, controller=pd, delay=ONE_SAMPLE))
            )
    for lat, name in ((Latency(), "none"), (ONE_SAMPLE, "actuator_1")):
        r = admittance_design(d, pd, RATIO, model="exact", delay=lat)
        c = r.coupling
        rows.append(
            ["exact", name, np.nan, r.value, np.nan, 1.0]
            + _verdict_row(verify(d, "admittance", c, controller=pd))
            + _verdict_row(verify(d, "admittance", c, controller=pd, delay=ONE_SAMPLE))
        )
    return rows


def exp_exact():
    d = hbfd()
    pd = PDController(paper.KP.value, paper.KD.value)
    out = {}
    # the impedance display's design plane
    K, B = np.meshgrid(KC_MAP, BC_MAP)
    cs = [SpringDamperCoupling(k, b) for k, b in zip(K.ravel(), B.ravel(), strict=True)]
    r0 = worst_radii(d, "impedance", cs, family=MAP_FAMILY)
    r1 = worst_radii(d, "impedance", cs, delay=ONE_SAMPLE, family=MAP_FAMILY)
    out["exact_map_impedance.csv"] = Log(
        ["k_c_Npm", "b_c_Nspm", "worst_radius", "worst_radius_delay"],
        np.c_[K.ravel(), B.ravel(), r0, r1],
        "impedance display, HBFD design model (b4 = 5 N*s/m): the worst spectral radius of the "
        "exact sampled loop over a family of passive terminations (below 1: stable for every one), "
        "without latency and with one sample at the actuator",
        None,
        {"family": MAP_FAMILY.describe()},
    )
    # the admittance display: the smallest stable coupling mass on b_c/m_c = 50 for each grasp
    # stiffness
    rows = []
    for kH in KH_MAP:
        fam = dataclasses.replace(DEFAULT_FAMILY, stiffness=(float(kH),))
        rows.append(
            [
                kH,
                smallest_stable_mass(d, pd, fam),
                smallest_stable_mass(d, pd, fam, delay=ONE_SAMPLE),
            ]
        )
    out["exact_mass_admittance.csv"] = Log(
        ["grasp_stiffness_Npm", "mc_smallest_stable_kg", "mc_smallest_stable_delay_kg"],
        np.array(rows),
        "admittance display, HBFD design model, PD 50 kN/m, 100 N*s/m, b_c = 50 m_c: for each "
        "grasp stiffness, the smallest m_c whose exact sampled loop is stable for every grasp "
        "mass, damping and environment of the default family (bisection to 0.1 %), without latency "
        "and with one sample at the actuator",
        None,
        {"family": DEFAULT_FAMILY.describe()},
    )
    rows = _impedance_design_rows(d)
    cols = ["b_c_Nspm", "model", "designed_for_latency", "kc_max_Npm"] + _VERDICT_COLS
    out["exact_designs_impedance.csv"] = Log(
        cols,
        rows,
        "impedance display, HBFD design model: the largest k_c for each b_c by eq. (9) under the "
        "discrete model eq. (2) and the sampled model, and by the exact loop itself (model exact, "
        "designed without latency or for one sample at the actuator), each verified in the exact "
        "sampled loop without latency and with one sample at the actuator (verified 1 = stable for "
        "every termination searched; margin = 1 - worst radius)",
        None,
        {"digits": CERTIFIED_DIGITS, "family": DEFAULT_FAMILY.describe()},
        search_tolerance(),
    )
    rows = _admittance_design_rows(d, pd)
    cols = [
        "model",
        "designed_for_latency",
        "wmin_radps",
        "mc_min_kg",
        "w_bind_radps",
        "converged",
    ] + _VERDICT_COLS
    out["exact_designs_admittance.csv"] = Log(
        cols,
        rows,
        "admittance display, HBFD design model, PD 50 kN/m, 100 N*s/m: the smallest m_c on b_c/m_c "
        "= 50 by eq. (21) under eq. (2) and the sampled model, for two lowest grid frequencies "
        "(converged 0: the bound binds at the grid's lowest frequency), and by the exact loop "
        "itself (designed without latency or for one sample at the actuator), each verified in the "
        "exact sampled loop without latency and with one sample at the actuator",
        None,
        {"digits": CERTIFIED_DIGITS, "family": DEFAULT_FAMILY.describe()},
        search_tolerance(),
    )
    return out
