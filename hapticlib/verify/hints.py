"""What to change when no coupling exists: the hints a verified design prints in its place
(:mod:`hapticlib.verify.checked`), each naming its cause (a latency at the environment, the
damper's edge of eq. (9), the velocity filter or the lag)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..design.couplings import SpringDamperCoupling
from ..design.delayed import delayed_twoport
from ..design.impedance import impedance_bound
from ..errors import InputError
from ..units import number
from .search import DEFAULT_FAMILY, MAX_EXACT_MASSES, verify

__all__ = ["impedance_hint", "admittance_hint"]

#: An environment's own explicit loop is named the cause where its radius exceeds 1 by this.
_EXPLICIT = 0.1


def _explicit_environment(device, lat, b_c, family, loop=None) -> str:
    """Why a latency between the coupling and the environment leaves no coupling: the
    environment is then integrated explicitly against the coupling's damper (module
    :mod:`hapticlib.verify.loop`), and its own loop, ``x_e(k+1) = x_e(k) - a x_e(k-N+1)`` with
    ``a = k_wall T/b_c`` (a wall) or ``b_c T/m`` (an object of mass ``m``), is stable only for
    ``a < 2 sin(pi/(2(2N - 1)))``, whatever ``k_c``. Empty where the exact loop at a vanishing
    ``k_c`` is broken by something else."""
    N = lat.environment
    chain = device.chain
    if not N or chain is None or chain.n > MAX_EXACT_MASSES or b_c <= 0:
        return ""
    late = tuple(e for e in family.environments if e in ("wall", "object", "free_constraint"))
    if not late:
        return ""
    # the environments that answer the coupling (and so answer late), at a soft k_c (1 N/m)
    v = verify(
        chain,
        "impedance",
        SpringDamperCoupling(1.0, b_c),
        delay=lat,
        family=dataclasses.replace(family, environments=late),
        **(loop or {}),
    )
    if not v.worst_radius > 1.0 + _EXPLICIT:
        return ""
    from .terminations import RANGES

    T = device.sample_time
    a = 2.0 * math.sin(math.pi / (2.0 * (2 * N - 1)))
    return (
        f"no k_c works: with {N} sample{'s' * (N != 1)} between the coupling and the environment "
        "the environment is integrated explicitly, behind the coupling, and its own loop through "
        f"the coupling's damper is unstable for a stiff or light environment whatever k_c (the "
        f"search: {v.worst.describe()}, spectral radius {number(v.worst_radius)}): a wall is "
        f"stable only below k_wall = {number(a, 3)} b_c/T = {number(a * b_c / T)} N/m, an object "
        f"only above m = b_c T/{number(a, 3)} = {number(b_c * T / a, 3)} kg, and the terminations "
        f"searched reach walls of {number(RANGES['k_wall'][1])} N/m and objects of "
        f"{number(RANGES['m_o'][0])} kg. "
        "Integrate the "
        "coupling and the environment together, implicitly in one step (a computation delay "
        "belongs at the actuator: --delay-at actuator), or keep the rendered environments "
        "softer and heavier than these limits (a larger b_c admits stiffer walls, a smaller one "
        "lighter objects), which the design's family of terminations does not assume"
    )


def impedance_hint(
    device, b_c, wmin, n, model="sampled", lat=None, family=DEFAULT_FAMILY, loop=None
) -> str:
    """What to change when no coupling exists: the cause a latency at the environment names
    (explicit integration), else where a coupling exists under eq. (9), sampled model (the
    largest ``b_c`` any ``k_c`` allows, with the first difference)."""
    if lat is not None and lat.environment and model == "exact":
        why = _explicit_environment(device, lat, b_c, family, loop)
        if why:
            return why
    vf = (loop or {}).get("velocity")
    lag = (loop or {}).get("actuator_lag", 0.0)
    if model == "exact" and ((vf is not None and not vf.is_difference) or lag):
        filtered = vf is not None and not vf.is_difference
        parts = [f"the damper on {vf.describe()}"] if filtered else []
        if lag:
            parts.append(f"an actuator lag of {number(lag)} s")
        if lat is not None and lat.total:
            parts.append(f"latency {lat.describe()}")
        return (
            f"no k_c is stable in the exact sampled loop with b_c = {number(b_c)} N·s/m and "
            + ", ".join(parts)
            + ": a termination of the family breaks every k_c the search tried; try a lower "
            "b_c, a higher cut-off, a shorter lag or less latency (python -m hapticlib map shows "
            "the stable region)"
        )
    model_b = "eq2" if device.kind == "measured" else "sampled"
    delayed = lat is not None and lat.actuator > 0
    try:
        grid = device.grid(wmin, n)
        edges = [_damper_edge(device, grid, model_b, None)]
        if delayed:
            edges.append(_damper_edge(device, grid, model_b, lat))
    except InputError:
        return ""
    with_lat = f" and latency {lat.describe()}" if lat is not None and lat.total else ""
    if delayed:
        edge, at = edges[1]
        plain = edges[0][0]
        if edge is None:
            return (
                f"no useful k_c works with b_c = {number(b_c)} N·s/m{with_lat}: with that latency "
                "eq. (9) admits no coupling on the sampled model whatever b_c; try less latency"
            )
        since = (
            f"; without the latency, below {number(plain)} N·s/m: the latency, not b_c alone, "
            "leaves no coupling"
            if plain is not None and b_c < plain
            else ""
        )
        return (
            f"no useful k_c works with b_c = {number(b_c)} N·s/m{with_lat}: with that latency "
            f"eq. (9) admits a coupling only with b_c below {number(edge)} N·s/m on the "
            f"{model_b} model{at} (and near that, only a vanishing k_c){since}. Try a lower b_c "
            "or less latency"
        )
    edge, at = edges[0]
    if edge is None:
        return ""
    return (
        f"no useful k_c works with b_c = {number(b_c)} N·s/m{with_lat}: eq. (9) admits a coupling "
        f"only with b_c below {number(edge)} N·s/m on the {model_b} model{at} (and near that, "
        "only a vanishing k_c)"
        + (
            "; the latency at the environment is in no two-port bound: the exact loop's search "
            "found none"
            if with_lat
            else ""
        )
    )


def _damper_edge(device, grid, model, lat):
    """The largest ``b_c`` eq. (9) admits with any ``k_c`` on the bound model's two-port, with
    the actuator's latency ``lat`` (or none): ``(edge, where)``, ``edge`` None where none;
    ``where`` names a grid edge it binds at (not converged)."""
    Y = delayed_twoport(
        device, grid, measured_force=False, model=model, delay=lat if lat is not None else None
    )[0]
    L = impedance_bound(Y)
    if not float(np.max(L)) > 0:
        return None, ""
    i = int(np.argmax(L))
    at = (
        ""
        if 0 < i < L.size - 1
        else f" (at the grid's edge, {number(float(grid[i]))} rad/s: not converged)"
    )
    return 1.0 / float(L[i]), at


def admittance_hint(ratio, lat, pre, model) -> str:
    """What to change when no coupling mass exists, naming the latency where there is one."""
    along = f"along b_c/m_c = {number(ratio)} 1/s"
    if lat.total:
        where = "in the exact sampled loop" if model == "exact" else f"on the {model} model"
        why = (
            f": the position loop is unstable with it (a pole of the display at |z| = "
            f"{number(pre.max_pole, 6)}, Llewellyn's precondition fails)"
            if model != "exact" and pre.holds is False
            else ""
        )
        return (
            f"no finite coupling mass works {along} {where} with latency {lat.describe()}{why}: "
            "try less latency, a softer PD loop or another ratio"
        )
    return f"no finite coupling mass works {along}: try another ratio, or a softer PD loop"
