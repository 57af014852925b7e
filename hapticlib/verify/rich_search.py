"""A search of families of networks for the one that breaks the loop at the lowest stiffness.

Part of :mod:`hapticlib.verify.rich_terminations`. A :class:`Structure` is a family of networks
of one structure with the log10 ranges of its parameters; :data:`FAMILIES` are those searched
(the grasp, tuned masses, ladders, Maxwell elements) and :data:`ENVIRONMENTS` the environments
with theirs. :func:`search` minimizes the critical stiffness
(:func:`~hapticlib.verify.rich_loop.critical_stiffness`) over a family and an environment by
random starts and a pattern search in log space, as the verification's refinement does, and
refines its end by bisection of the radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..design.couplings import SpringDamperCoupling
from ..model.device import Device
from .rich_loop import UNSTABLE_TOL, critical_stiffness, radii
from .rich_networks import Network

__all__ = ["Structure", "FAMILIES", "ENVIRONMENTS", "search", "SearchResult"]


@dataclass(frozen=True)
class Structure:
    """A family of networks of one structure: a function of a parameter vector (SI values, one
    row per network) and the parameters' names and ranges (log10 bounds)."""

    name: str
    params: tuple  # names
    lo: tuple  # log10 lower bounds
    hi: tuple  # log10 upper bounds
    build: object  # (values: dict of arrays, i) -> Network
    describe: str = ""

    def networks(self, values: dict) -> list:
        nb = len(next(iter(values.values())))
        return [self.build(values, i) for i in range(nb)]


#: log10 ranges of the networks' elements, the verification's RANGES (a damper up to 1e4):
#: within them the stiffest internal mode, sqrt(1e7 / 1e-3) = 1e5 rad/s, is exponentiated over
#: a sample to far better than UNSTABLE_TOL (a 0.1 g mass on 1e8 N/m, 1e6 rad/s, is not: its
#: lossless mode comes out at |z| = 1 + 1e-8).
_M = (-3.0, 1.0)  # kg: 1 g to 10 kg
_B = (-2.0, 4.0)  # N*s/m
_K = (0.0, 7.0)  # N/m


def _grasp_part(v, i):
    return float(v["m_H"][i]), float(v["b_H"][i]), float(v["k_H"][i])


def _build_grasp(v, i):
    return Network.grasp(*_grasp_part(v, i))


def _build_tmd(count):
    def build(v, i):
        mH, bH, kH = _grasp_part(v, i)
        masses = tuple(float(v[f"m{j}"][i]) for j in range(1, count + 1))
        links = [(1, 0, kH, bH)] + [
            (1, 1 + j, float(v[f"k{j}"][i]), float(v[f"b{j}"][i])) for j in range(1, count + 1)
        ]
        return Network(masses, tuple(links), (), mH)

    return build


def _build_ladder(count):
    def build(v, i):
        mH, bH, kH = _grasp_part(v, i)
        masses = tuple(float(v[f"m{j}"][i]) for j in range(1, count + 1))
        links = [(1, 0, kH, bH)]
        prev = 1
        for j in range(1, count + 1):
            links.append((prev, 1 + j, float(v[f"k{j}"][i]), float(v[f"b{j}"][i])))
            prev = 1 + j
        links.append((prev, 0, float(v["k_g"][i]), float(v["b_g"][i])))
        return Network(masses, tuple(links), (), mH)

    return build


def _build_maxwell(v, i):
    mH, bH, kH = _grasp_part(v, i)
    return Network(
        (float(v["m1"][i]),),
        ((1, 0, kH, bH), (1, 2, float(v["k1"][i]), 0.0)),
        (
            (1, 0, float(v["k_s"][i]), float(v["b_s"][i])),
            (2, 0, float(v["k_t"][i]), float(v["b_t"][i])),
        ),
        mH,
    )


def _structure(name, extra, build, describe):
    params = ("m_H", "b_H", "k_H") + tuple(p for p, _ in extra)
    lo = (_M[0], _B[0], _K[0]) + tuple(r[0] for _, r in extra)
    hi = (_M[1], _B[1], _K[1]) + tuple(r[1] for _, r in extra)
    return Structure(name, params, lo, hi, build, describe)


def _tmd_extra(count):
    return [
        (f"{p}{j}", r) for j in range(1, count + 1) for p, r in (("m", _M), ("k", _K), ("b", _B))
    ]


#: The families searched: the grasp itself (for comparison), one and two tuned masses at the
#: handle (resonant grasps, Foster-like), ladders of two and three masses grounded at the end
#: (Cauer-like), and Maxwell elements (springs in series with dampers, to ground and behind a
#: mass).
FAMILIES = {
    "grasp": _structure("grasp", [], _build_grasp, "a grasp: m_H, b_H, k_H"),
    "tuned_mass": _structure(
        "tuned_mass", _tmd_extra(1), _build_tmd(1), "a grasp and a mass on a spring-damper"
    ),
    "two_tuned_masses": _structure(
        "two_tuned_masses",
        _tmd_extra(2),
        _build_tmd(2),
        "a grasp and two masses on spring-dampers (a two-resonator Foster form)",
    ),
    "ladder2": _structure(
        "ladder2",
        _tmd_extra(2) + [("k_g", _K), ("b_g", _B)],
        _build_ladder(2),
        "a grasp and a ladder of two masses on spring-dampers, grounded (a Cauer form)",
    ),
    "ladder3": _structure(
        "ladder3",
        _tmd_extra(3) + [("k_g", _K), ("b_g", _B)],
        _build_ladder(3),
        "a grasp and a ladder of three masses on spring-dampers, grounded (a Cauer form)",
    ),
    "maxwell": _structure(
        "maxwell",
        [("m1", _M), ("k1", _K), ("k_s", _K), ("b_s", _B), ("k_t", _K), ("b_t", _B)],
        _build_maxwell,
        "a grasp, a Maxwell element to ground and a mass on a spring held by another",
    ),
}

#: The environments and their parameters' log10 ranges (the loop's own as the verification's
#: RANGES; the trapezoidal object's damper down to 1e-4 N*s/m, nearly lossless).
ENVIRONMENTS = {
    "tustin_object": (("m_o", (-3.0, 1.0)), ("b_o", (-4.0, 3.0)), ("k_o", (0.0, 7.0))),
    "pinned": (),
    "wall": (("k_wall", (2.0, 7.0)),),
    "free_penalty": (),
    "free_constraint": (),
    "object": (("m_o", (-3.0, 1.0)), ("k_o", (0.0, 7.0))),
}


def _values(struct: Structure, env: str, u: np.ndarray) -> tuple:
    names = struct.params + tuple(p for p, _ in ENVIRONMENTS[env])
    vals = {name: 10.0 ** u[:, j] for j, name in enumerate(names)}
    net = {k: vals[k] for k in struct.params}
    envp = {k: vals[k] for k, _ in ENVIRONMENTS[env]}
    return net, envp


def _bounds(struct: Structure, env: str):
    lo = np.array(struct.lo + tuple(r[0] for _, r in ENVIRONMENTS[env]))
    hi = np.array(struct.hi + tuple(r[1] for _, r in ENVIRONMENTS[env]))
    return lo, hi


def _crit(device, b_c, struct, env, u, delay, grid):
    net_v, env_v = _values(struct, env, u)
    with np.errstate(all="ignore"):
        return critical_stiffness(
            device, b_c, struct.networks(net_v), env, grid=grid, delay=delay, **env_v
        )


#: The coarse grid of the random starts (relative to the search's ``k_max``) and the local
#: window of the pattern search around the current critical stiffness.
_COARSE = np.geomspace(0.25, 1.0, 24)
_LOCAL = np.geomspace(0.96, 1.04, 9)


@dataclass(frozen=True)
class SearchResult:
    """The termination with the smallest critical stiffness found by :func:`search` in one
    family and environment.

    Attributes
    ----------
    family, environment : str
    k_crit : float
        The smallest ``k_c`` (N/m) at which it makes the loop unstable (``inf``: none up to the
        search's ``k_max``), refined by bisection of the loop's radius.
    network : Network
    env_params : dict
    evaluated : int
        How many terminations were evaluated (each at every ``k_c`` of its grid).
    point : tuple
        Its log10 coordinates in the family's parameters.
    """

    family: str
    environment: str
    k_crit: float
    network: Network
    env_params: dict
    evaluated: int
    point: tuple = ()


def search(
    device: Device,
    b_c: float,
    family: str,
    environment: str,
    *,
    k_max: float,
    delay=0.0,
    starts: int = 256,
    refine: int = 4,
    budget: int = 60,
    seed: int = 0,
    start_points=None,
) -> SearchResult:
    """The network of ``family`` (and environment parameters) that goes unstable at the smallest
    coupling stiffness ``k_c`` (damping ``b_c``), up to ``k_max``: ``starts`` random points
    (log-uniform in the family's ranges, seeded) on a coarse grid of ``k_c`` from ``k_max/4``,
    then a pattern search (every coordinate up and down in one batch, the best move taken, the
    step halved when none helps, down to 0.01 decade) from the ``refine`` lowest, each move
    judged on a window of ``+-4 %`` around the current value; the end is refined by bisection
    of the radius. ``start_points`` (log10 rows) join the random ones."""
    struct = FAMILIES[family]
    lo, hi = _bounds(struct, environment)
    d = lo.size
    rng = np.random.default_rng(seed)
    U = lo + (hi - lo) * rng.random((starts, d))
    if start_points is not None:
        U = np.vstack([np.atleast_2d(start_points), U])
    kc = _crit(device, b_c, struct, environment, U, delay, k_max * _COARSE)
    evaluated = len(kc)
    best_u, best_k = U[int(np.argmin(kc))], float(np.min(kc))
    for i in np.argsort(kc, kind="stable")[:refine]:
        if not np.isfinite(kc[i]):
            break
        u, ku, step = U[i].copy(), float(kc[i]), 0.5
        for _ in range(budget):
            if step < 0.01:
                break
            trials = np.repeat(u[None], 2 * d, axis=0)
            for j in range(d):
                trials[2 * j, j] += step
                trials[2 * j + 1, j] -= step
            trials = np.clip(trials, lo, hi)
            kt = _crit(device, b_c, struct, environment, trials, delay, ku * _LOCAL)
            evaluated += len(kt)
            k = int(np.argmin(kt))
            if kt[k] < ku * (1 - 1e-9):
                u, ku = trials[k], float(kt[k])
                step = min(step * 1.5, 1.0)
            else:
                step /= 2
        if ku < best_k:
            best_u, best_k = u, ku
    net_v, env_v = _values(struct, environment, best_u[None])
    net = struct.networks(net_v)[0]
    envp = {k: float(v[0]) for k, v in env_v.items()}
    if np.isfinite(best_k):
        best_k = _bisect_critical(device, b_c, net, environment, delay, envp, best_k)
    return SearchResult(
        family, environment, best_k, net, envp, evaluated, tuple(float(x) for x in best_u)
    )


def _bisect_critical(device, b_c, net, environment, delay, envp, k0, rtol=1e-7):
    """The critical stiffness of one network near ``k0``, by bisection of the radius."""

    def unstable(k):
        r = radii(device, SpringDamperCoupling(k, b_c), [net], environment, delay=delay, **envp)
        return r[0] >= 1.0 + UNSTABLE_TOL

    lo, hi = k0 / 1.05, k0 * 1.05
    while unstable(lo) and lo > k0 / 1e3:
        lo /= 1.05
    while not unstable(hi) and hi < k0 * 1e3:
        hi *= 1.05
    while hi / lo > 1 + rtol:
        mid = math.sqrt(lo * hi)
        if unstable(mid):
            hi = mid
        else:
            lo = mid
    return hi
