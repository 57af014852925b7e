"""Between the guarantee and the search, on the HBFD: the logs of the experiment
``guarantee_search`` (chapter "Beyond eq. (2)", section "Between the guarantee and the search").

At ``b_c`` = 100 N·s/m the sampled model's bound of eq. (9) guarantees stability for every
passive termination up to about 50.0 kN/m, and the exact loop's search of grasps and the loop's
own environments finds it stable up to about 92.8 kN/m. This experiment searches a much richer
passive family for a termination that breaks 60, 75 and 92 kN/m
(:mod:`hapticlib.verify.rich_terminations`): at the handle, mechanical networks (a grasp, one and
two tuned masses, ladders of two and three masses, Maxwell elements); at the coupling, the
loop's own environments (integrated by backward Euler, as the simulator's) and a passive
discrete object integrated by the trapezoidal rule, which, unlike backward Euler, dissipates
nothing. For each pair the search gives the smallest coupling stiffness at which a termination
of it makes the loop unstable, and that termination's radius at 60, 75 and 92 kN/m
(``guarantee_search.csv``). The checks (``guarantee_search_checks.csv``): the guarantee, the
stiffness up to which the hands-off environment port (``Y22 + 1/Z_c`` of the sampled model,
which is exact with the hands off) stays passive, the search's own limit; the terminations
built from the two-port's worst phase (:func:`~hapticlib.verify.rich_terminations.phase_matched`)
at each stiffness; and the worst termination found stepped sample by sample
(:func:`~hapticlib.verify.rich_terminations.step_simulation`, independent of the loop's maps: the
simulator's environments are backward Euler's and cannot express a trapezoidal object), its
growth rate against the radius's ``ln(r)/T``. The terminations themselves, the searches' end
points with the trapezoidal object and the matched ones, are ``guarantee_search_terminations.csv``.
"""

from __future__ import annotations

import math

import numpy as np

from ..design.couplings import SpringDamperCoupling
from ..design.impedance import kc_bound
from ..model.device import hbfd
from ..verify.checked import _search_impedance
from ..verify.latencies import Latency
from ..verify.rich_terminations import (
    ENVIRONMENTS,
    FAMILIES,
    phase_matched,
    radii,
    search,
    step_simulation,
)
from ..verify.search import DEFAULT_FAMILY
from .log import Log, Tolerance

__all__ = [
    "B_C",
    "TARGETS",
    "K_MAX",
    "SEARCH",
    "exp_guarantee_search",
    "port_passive_limit",
]

B_C = 100.0  # N*s/m, section VI
TARGETS = (60e3, 75e3, 92e3)  # N/m: between the guarantee and the search
K_MAX = 140e3  # N/m: the searches look for instability up to this stiffness
#: The searches' settings: random starts per family and environment, refinements, the pattern
#: search's budget, the seed.
SEARCH = {"starts": 200, "refine": 3, "budget": 60, "seed": 7}
#: The run of the independent step-by-step simulation, s.
SIM_DURATION = 60.0
SIM_KC = (50e3,) + TARGETS

_END = (
    "the end of a search: a move counts only if it lowers the critical stiffness by more than "
    "1e-9 relative, so rounding rarely steers it, but where two routes tie to that the end "
    "point, and with it the count of terminations evaluated, may move on another machine"
)


def port_passive_limit(device, b_c: float, lo: float = 1e3, hi: float = 1e6) -> float:
    """The largest ``k_c`` (N/m) for which the environment port of the sampled model with the
    hands off, ``Y22 + 1/Z_c``, has a non-negative real part on the grid (bisection): beyond
    it a lossless discrete environment closes the hands-off loop on the unit circle."""
    T = device.sample_time
    w = device.grid(1.0, 40_000)
    Y22 = device.twoport(w, measured_force=False, model="sampled")[0][:, 1, 1]

    def passive(k):
        return float(np.min((Y22 + 1.0 / SpringDamperCoupling(k, b_c).impedance(w, T)).real)) >= 0

    for _ in range(200):
        if hi / lo <= 1 + 1e-12:
            break
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if passive(mid) else (lo, mid)
    return lo


def _embedded(family: str, env: str, grasp_end: dict):
    """The grasp family's end point in a richer family: the grasp and the environment as found,
    every other element at the low end of its range (a 1 g mass on 1 N/m, 0.01 N*s/m: next to
    nothing), so that a richer family starts where the grasps end (``None`` for the grasps)."""
    if family == "grasp" or env not in grasp_end:
        return None
    struct = FAMILIES[family]
    g = grasp_end[env]
    u = list(g[:3]) + list(struct.lo[3:]) + list(g[3:])
    return np.array(u)[None]


def _targets(device, network, env, params):
    return radii(device, [SpringDamperCoupling(k, B_C) for k in TARGETS], [network], env, **params)[
        :, 0
    ]


def _parameters(res) -> list:
    """``(name, value)`` of a search's end point: the family's parameters and the environment's
    (SI units, as :data:`~hapticlib.verify.rich_terminations.FAMILIES` names them)."""
    struct = FAMILIES[res.family]
    names = struct.params + tuple(p for p, _ in ENVIRONMENTS[res.environment])
    return [(name, 10.0**u) for name, u in zip(names, res.point, strict=True)]


def _searches(d):
    """Every family's search in every environment: the rows of ``guarantee_search.csv``, each
    family's search with the trapezoidal object and those end points' parameters."""
    rows, grasp_end, worst, terms = [], {}, {}, []
    for family in FAMILIES:
        for env in ENVIRONMENTS:
            res = search(
                d,
                B_C,
                family,
                env,
                k_max=K_MAX,
                start_points=_embedded(family, env, grasp_end),
                **SEARCH,
            )
            if family == "grasp":
                grasp_end[env] = res.point
            r = _targets(d, res.network, env, res.env_params)
            rows.append(
                [family, env, float(res.evaluated), res.k_crit, *(float(x) - 1.0 for x in r)]
            )
            if env == "tustin_object":  # the counterexamples: their end points, stored
                worst[family] = res
                terms += [[family, name, v] for name, v in _parameters(res)]
    return rows, worst, terms


def _matched(d, checks: list, terms: list) -> None:
    """The terminations built from the two-port's worst phase at each target: their rows of the
    checks and their parameters, appended to ``checks`` and ``terms``."""
    for k in TARGETS:
        m = phase_matched(d, SpringDamperCoupling(k, B_C))
        r = radii(d, SpringDamperCoupling(k, B_C), [m.network], "tustin_object", **m.env_params)
        checks.append(["matched", k, float(r[0]) - 1.0, m.w0, np.nan, np.nan])
        (_, _, kH, bH) = m.network.links[0]
        name = f"matched_{k / 1e3:.0f}kNpm"
        terms += [
            [name, p, v]
            for p, v in (
                ("m_H", m.network.handle_mass),
                ("b_H", bH),
                ("k_H", kH),
                ("m_o", m.env_params["m_o"]),
                ("k_o", m.env_params["k_o"]),
            )
        ]


def _simulated(d, w) -> list:
    """The grasp family's worst termination ``w`` stepped sample by sample at each of
    :data:`SIM_KC`: its rows of the checks."""
    checks = []
    mH, (_, _, kH, bH) = w.network.handle_mass, w.network.links[0]
    grasp = (mH, bH, kH)
    obj = (w.env_params["m_o"], w.env_params["b_o"], w.env_params["k_o"])
    for k in SIM_KC:
        c = SpringDamperCoupling(k, B_C)
        r = float(radii(d, c, [w.network], "tustin_object", **w.env_params)[0])
        growth = step_simulation(d, c, grasp, obj, duration=SIM_DURATION)[2]
        checks.append(["simulation", k, r - 1.0, np.nan, math.log(r) / d.sample_time, growth])
    return checks


def exp_guarantee_search():
    d = hbfd()
    rows, worst, terms = _searches(d)
    cols = [
        "family",
        "environment",
        "terminations_evaluated",
        "k_crit_Npm",
        "radius_minus_1_at_60kNpm",
        "radius_minus_1_at_75kNpm",
        "radius_minus_1_at_92kNpm",
    ]
    tol = {
        "terminations_evaluated": Tolerance(rel=0.5, why=_END),
        "k_crit_Npm": Tolerance(rel=1e-3, why=_END),
        **{
            c: Tolerance(
                rel=1e-2,
                atol=1e-6,
                why="the radius at the search's end point (" + _END + "); where the loop is "
                "stable it is a lightly damped mode's, 1 - 1e-7 or so, set by where on a flat "
                "ridge the search ends",
            )
            for c in cols[4:]
        },
    }
    out = {
        "guarantee_search.csv": Log(
            cols,
            rows,
            "impedance display, HBFD design model (b4 = 5 N*s/m), b_c = 100 N*s/m: for each family "
            "of passive terminations at the handle and each environment (the loop's own, "
            "integrated by backward Euler, and a trapezoidal object), the smallest coupling "
            "stiffness k_crit at which a termination of it makes the exact sampled loop unstable "
            f"(searched up to {K_MAX:g} N/m; inf: none), and that termination's spectral radius "
            "at 60, 75 and 92 kN/m less 1 (above 0: unstable)",
            None,
            {
                "families": {k: v.describe for k, v in FAMILIES.items()},
                "environments": {k: [p for p, _ in v] for k, v in ENVIRONMENTS.items()},
                "parameter_ranges_log10": {
                    k: dict(zip(v.params, zip(v.lo, v.hi, strict=True), strict=True))
                    for k, v in FAMILIES.items()
                },
                "search": SEARCH,
            },
            tol,
        )
    }
    # the checks: the guarantee, the hands-off port's passivity, the search; the matched
    # terminations; the worst one stepped independently
    g = kc_bound(d, B_C, model="sampled")
    searched, _ = _search_impedance(d, B_C, Latency(), DEFAULT_FAMILY)
    checks = [
        ["guarantee", g.kc_max, np.nan, g.w_bind, np.nan, np.nan],
        ["port_passive", port_passive_limit(d, B_C), np.nan, np.nan, np.nan, np.nan],
        ["searched", searched.bracket[0], np.nan, np.nan, np.nan, np.nan],
    ]
    _matched(d, checks, terms)
    checks += _simulated(d, worst["grasp"])
    out["guarantee_search_terminations.csv"] = Log(
        ["termination", "parameter", "value"],
        terms,
        "the terminations behind the other two logs (SI units: kg, N*s/m, N/m): for each family "
        "with the trapezoidal object, the end point of its search (the parameters of "
        "hapticlib.verify.rich_terminations.FAMILIES and the object's m_o, b_o, k_o; the grasp "
        "family's is the one simulated); matched_*: the termination built from the two-port's "
        "worst phase at that k_c (a grasp m_H, b_H, k_H and a lossless object m_o, k_o)",
        None,
        {},
        {"value": Tolerance(rel=0.1, why=_END + "; two steps of the pattern search are 5 %")},
    )
    out["guarantee_search_checks.csv"] = Log(
        [
            "check",
            "k_c_Npm",
            "radius_minus_1",
            "w0_radps",
            "growth_predicted_per_s",
            "growth_simulated_per_s",
        ],
        checks,
        "impedance display, HBFD design model, b_c = 100 N*s/m: guarantee = the largest k_c of "
        "eq. (9) on the sampled model (w0: where it binds); port_passive = the largest k_c for "
        "which Y22 + 1/Z_c of the sampled model (the hands-off environment port, exact) is "
        "passive; searched = the exact loop's search's last stable k_c (its bisection); matched = "
        "the termination built from the two-port's worst phase at that k_c (w0) and its radius "
        "less 1; "
        "simulation = the grasp family's worst termination with the trapezoidal object, its "
        "radius less 1, the growth rate ln(r)/T it predicts and the growth rate of an independent "
        f"step-by-step simulation ({SIM_DURATION:g} s, the second half's RMS per second)",
        None,
        {},
        {
            "k_c_Npm": Tolerance(rel=1e-6, why="a bisection's end (the searched row)"),
            "radius_minus_1": Tolerance(
                rel=1e-2, atol=1e-9, why="the radius at a search's end point (" + _END + ")"
            ),
            "w0_radps": Tolerance(rel=1e-6, why="a grid point chosen by a minimum"),
            "growth_predicted_per_s": Tolerance(rel=1e-2, atol=1e-4, why="ln(r)/T of the radius"),
            "growth_simulated_per_s": Tolerance(
                rel=1e-2, atol=1e-4, why="a fit to a simulated run of the search's end point"
            ),
        },
    )
    return out
