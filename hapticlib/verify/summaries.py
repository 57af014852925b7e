"""What a checked result says in words: the summary of a design, a Z-width report, a
verification (:mod:`hapticlib.verify.checked_results`, their ``summary()``), the margins first,
each claim with its reasons; the command line prints it (its JSON is the result's ``to_dict()``).

The coupling network's gains, units and direction are :func:`hapticlib.design.network.network`'s,
never a comparison of display names.
"""

from __future__ import annotations

import math

from ..design.network import network
from ..units import number

__all__ = ["design", "report", "verification", "map_line", "checks", "radius", "loop_phrase"]

#: How a gain's unit is printed beside its SI value (a stiffness in kN/m).
_SCALED = {"N/m": (1e3, "kN/m")}
#: The symbol and unit of each gain option.
_UNITS = {
    "kc": ("k_c", "N/m"),
    "bc": ("b_c", "N·s/m"),
    "kp": ("k_p", "N/m"),
    "kd": ("k_d", "N·s/m"),
    "mc": ("m_c", "kg"),
}


def _first_gain(net) -> tuple:
    """The designed gain's symbol, printed scale and unit, and its direction's words."""
    scale, unit = _SCALED.get(net.gain_units[0], (1.0, net.gain_units[0]))
    extreme, side = ("largest", "up to") if net.designs_largest else ("smallest", "from")
    return net.gain_names[0], scale, unit, extreme, side


def radius(r: float) -> str:
    """A spectral radius by its distance from 1, to the two digits that distance is known to
    (the radius's own digits beyond are rounding, and differ between machines)."""
    if r != r or r in (float("inf"), float("-inf")):
        return str(r)
    return f"1 {'+' if r >= 1 else '-'} {number(abs(r - 1), 2)}"


def _margin_lines(m, what: str) -> list:
    """The margins first: what an engineer can use (:mod:`hapticlib.verify.margins`)."""
    if m is None:
        return []
    return _broken_lines(m, what) + [
        f"margins of {what} in the exact sampled loop, against the terminations searched:",
        f"  {m.describe_gain()}",
        f"  {m.describe_delay()}",
    ]


def _broken_lines(m, what: str) -> list:
    """A termination the margins' searches found that breaks the coupling its own verification
    passed: the verdict is then unstable."""
    if m.broken_by is None:
        return []
    return [
        f"WARNING: {what} is UNSTABLE in the exact sampled loop: its verification passed it, but "
        f"the margins' searches found a termination that breaks it, {m.broken_by.describe()}"
    ]


def loop_phrase(delay, velocity, actuator_lag) -> str:
    """``latency: ...`` and, where they are not the defaults, the velocity and the lag."""
    out = f"latency: {delay.describe()}"
    if velocity.kind != "difference":
        out += f"; damper on {velocity.describe()}"
    if actuator_lag:
        out += f"; actuator lag {number(actuator_lag * 1e3, 6)} ms"
    return out


def _unverified(device) -> str:
    from .search import MAX_EXACT_MASSES

    if device.chain is not None and device.chain.n > MAX_EXACT_MASSES:
        return (
            "not verified in the exact sampled loop: it handles chains of at most "
            f"{MAX_EXACT_MASSES} masses"
        )
    return "not verified in the exact sampled loop: it needs a lumped-mass chain"


def checks(res, what: str, device, feasible: bool = True) -> list:
    """The checks every design and report carries: the margins, precondition, exact-loop
    verification, passivity (of a coupling: none where a design found none)."""
    pre, v, pas = res.precondition, res.verification, res.passivity
    lines = _margin_lines(res.margins, what)
    if pre.holds is None:
        lines.append(
            "Llewellyn's precondition (no pole outside the unit circle) is not checked: the device "
            "has no model"
        )
    elif not pre.holds:
        lines.append(
            "WARNING: the two-port has a pole outside the unit circle "
            f"(|p| = {number(pre.max_pole, 6)}): Llewellyn's criteria do not apply"
        )
    phrase = loop_phrase(res.delay, res.velocity, res.actuator_lag)
    if v is None:
        lines += [_unverified(device)] if feasible else []
    elif v.stable and not res.verified:
        lines.append(
            f"NOT verified in the exact sampled loop ({phrase}): its own search passed it "
            f"({v.checked} loops; worst spectral radius {radius(v.worst_radius)}), but a "
            "termination the margins' searches found breaks it (above)"
        )
    elif v.stable:
        lines.append(
            f"verified in the exact sampled loop ({phrase}): stable against every termination "
            f"searched ({v.checked} loops; worst spectral radius {radius(v.worst_radius)})"
        )
    else:
        lines.append(
            f"WARNING: {what} is UNSTABLE in the exact sampled loop ({phrase}): spectral "
            f"radius {radius(v.worst_radius)} with {v.worst.describe()}"
        )
    left_out = [x for x, on in (("latency", res.delay.total), ("lag", res.actuator_lag)) if on]
    without = f", without the {' and the '.join(left_out)}" if left_out else ""
    if pas.passive is not None:
        where = "the sampled model" + without
        lines.append(
            f"passive: the haptic interface two-port dissipates at every grid frequency ({where})"
            if pas.passive
            else f"not passive on {where} (stable against every termination "
            "searched is a weaker property than passive)"
        )
    if pas.closed_form is not None:
        form = (
            "b > k_c T/2 + b_c"
            if res.velocity.kind == "difference"
            else "b > k_c T/2 + b_c max(-Re e^{-j wT} H), the damper's filter H"
        )
        lines.append(
            f"Colgate-Schenkel (one mass, {form}{without}): "
            f"{'passive' if pas.closed_form else 'not passive'}"
        )
    return lines


def _bound(b) -> list:
    """Where the bound of eq. (9) or (21) binds, and how far it is known."""
    text = (
        f"the bound of {b.equation} binds at {number(b.w_bind, 4)} rad/s (grid of {b.n} points "
        f"from {number(b.certified_from, 4)} rad/s)"
    )
    if not b.converged:
        text += (
            f"; it binds at the grid's lowest frequency, so the design is certified only from "
            f"{number(b.certified_from, 4)} rad/s up (a lower --wmin asks for more)"
        )
    if b.uncertainty > 1e-6:
        text += (
            f"; known to {number(b.uncertainty, 2)} relative (the bound cancels at low frequency)"
        )
    return [text]


def _value(x, scale: float, unit: str, digits) -> str:
    """``x / scale`` to its digits (6 where ``digits`` is None or 0) and its unit."""
    return f"{number(x / scale, digits or 6)} {unit}"


def _claims(res, net) -> list:
    """The two claims side by side, guarantee first."""
    g, s = res.guarantee, res.searched
    name, scale, unit, _, side = _first_gain(net)
    word = f"{name} {side}"
    lines = []
    if g is not None and g.exists and g.converged:
        lines.append(
            f"guaranteed: {word} {_value(g.value, scale, unit, g.digits)} is stable for EVERY "
            f"passive termination ({g.claim()}; {g.digits} significant digits"
            + (f"; {g.reason}" if g.reason else "")
            + ")"
        )
    elif g is not None and g.exists:
        lines.append(
            f"guaranteed: not converged: the bound at the grid's lower edge w = "
            f"{number(g.bound.certified_from, 6)} rad/s, {word} "
            f"{_value(g.value, scale, unit, 0)}, is not an answer (a lower --wmin asks for more; "
            f"{g.claim()})"
        )
    else:
        lines.append(f"guaranteed: none ({g.reason if g is not None else 'not computed'})")
    if s is not None and s.value is not None:
        lines.append(
            f"searched: {word} {_value(s.value, scale, unit, s.digits)} is stable against every "
            f"termination of the family searched (a falsification search, not a proof: "
            f"{s.family}; its virtual environments are integrated by backward Euler, and an "
            "energy-conserving one can break it down to the guarantee)"
        )
    elif s is not None:
        lines.append(f"searched: none ({s.reason})")
    return lines


_CLAIM = {
    "guaranteed": "the guarantee",
    "searched": "the searched value",
    "bound": "the bound of the model, neither the guarantee nor the searched value",
}


def _digits_note(res) -> str:
    b = res.bound
    if b is not None and not b.converged:
        return (
            f"not converged: the bound at the grid's lower edge w = {number(b.certified_from, 6)} "
            "rad/s, not an answer"
        )
    return f"{res.digits} significant digits; {_CLAIM[res.claim]}"


def _shown(gains: dict) -> str:
    return ", ".join(f"{_UNITS[k][0]} = {number(v, 6)} {_UNITS[k][1]}" for k, v in gains.items())


def design(res, device) -> str:
    """:meth:`CheckedDesign.summary <hapticlib.verify.checked_results.CheckedDesign.summary>`."""
    net, c = network(res.display), res.coupling
    name, scale, unit, extreme, _ = _first_gain(net)
    given = {n.replace("_", ""): res.parameters[n] for n in net.gain_names if n in res.parameters}
    if res.controller is not None:  # the PD loop, given
        given.update(kp=res.controller.k_p, kd=res.controller.k_d)
    title = f"{device.name}: {res.display} display, {_shown(given)}, model {res.model}"
    if c is None:
        line = f"no coupling: {res.hint or f'no {name} works'}"
    elif net.gain_names[1] in res.parameters:  # one gain designed
        si = f"{number(res.value, 6)} {net.gain_units[0]}"
        line = f"{extreme} {name}: {_value(res.value, scale, unit, res.digits)} ({si}, "
        line += f"{_digits_note(res)})"
    else:  # both gains designed
        second = f"{net.gain_names[1]} = {number(c.gains[1], res.digits)} {net.gain_units[1]}"
        line = f"{extreme} coupling: {name} = {number(res.value, 6)} {net.gain_units[0]}, "
        line += f"{second} ({_digits_note(res)})"
    bound = _bound(res.bound) if res.feasible and res.bound is not None else []
    lines = checks(res, "this design", device, feasible=res.feasible)
    return "\n".join([title, *_claims(res, net), line, *bound, *lines])


def report(res, device) -> str:
    """:meth:`CheckedReport.summary <hapticlib.verify.checked_results.CheckedReport.summary>`."""
    rep, f = res.report, res.report.figures
    gains = {k: v for k, v in rep.to_dict().items() if k in _UNITS}  # the PD loop's first
    parts = []
    for name, unit, digits in (("k_max", "N/m", 5), ("b_min", "N·s/m", 4), ("m_min", "kg", 4)):
        u, value = f.uncertainty(name), getattr(f, name)
        if u <= 1e-4:
            note = ""
        elif math.isfinite(u):
            note = f" (±{number(u, 2)} relative)"
        else:
            note = f" (not resolved: ±{number(getattr(f, name + '_error'), 2)} {unit})"
        parts.append(f"{name} = {number(value, digits)} {unit}{note}")
    return "\n".join(
        [
            f"{device.name}: {res.display} display, {_shown(gains)}",
            f"unconditionally stable (Llewellyn, {rep.equation}, on the grid): "
            f"{'yes' if rep.unconditionally_stable else 'no'}",
            ", ".join(parts) + f" (at {number(f.w0, 6)} rad/s)",
            *checks(res, "this coupling", device),
        ]
    )


def verification(res, device, gains: dict) -> str:
    """:meth:`CheckedVerification.summary
    <hapticlib.verify.checked_results.CheckedVerification.summary>` (the margins first)."""
    v, m = res.verification, res.margins
    return "\n".join(
        [
            f"{device.name}: {m.display} display, {_shown(gains)}, "
            f"{loop_phrase(v.delay, v.velocity, v.actuator_lag)}",
            f"{'stable' if res.stable else 'UNSTABLE'} in the exact sampled loop against every "
            f"termination searched ({v.checked} loops)",
            *_broken_lines(m, "this coupling"),
            f"  {m.describe_gain()}",
            f"  {m.describe_delay()}",
            f"worst spectral radius {radius(v.worst_radius)} "
            f"({'below' if v.stable else 'not below'} 1), with {v.worst.describe()}",
            "a search of passive terminations (hapticlib.verify.search), not a proof; the margins "
            "are against the same terminations",
        ]
    )


def map_line(m) -> str:
    """:meth:`StableMap.summary <hapticlib.verify.maps.StableMap.summary>`: the largest stable
    ``k_c`` of each row (``b_c``, or ratio), or the smallest stable ``m_c``."""
    name, scale, unit, extreme, _ = _first_gain(network(m.display))
    per = "ratio b_c/m_c (1/s)" if m.ratio else "b_c (N·s/m)"
    shown = [
        f"{number(s, 6)}: " + ("none" if math.isnan(x) else number(x / scale, 4))
        for s, x in zip(m.second, m.boundary(), strict=True)
    ]
    return (
        f"{m.label()}: {int(m.stable.sum())} of {m.radius.size} stable; {extreme} stable {name} "
        f"({unit}) by {per}: " + ", ".join(shown)
    )
