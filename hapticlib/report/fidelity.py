"""The fidelity table: every figure and number of the paper beside ours, with an honest tally.

One row per figure with a result and per value the paper states (:mod:`hapticlib.paper`):
the paper's value, ours (computed here, from the model or from the stored simulated logs in
``data/experiments``, each log checked against the manifest first), the tolerance (written once,
in :mod:`hapticlib.paper`), a status and one sentence on any gap. Each paper value is one row:
a boolean that restates another row is part of that row, not a row of its own.

The rows are data: :data:`~hapticlib.report.claims.CLAIMS`, one claim of the paper a row, each
evaluated by :func:`rows` on the numbers :func:`facts` computes. The kinds, the statuses, the
rules that give them and the claims' form are in :mod:`hapticlib.report.tally` (re-exported
here).
"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .. import paper
from ..design.admittance import (
    admittance_display,
    admittance_interface,
    admittance_zwidth,
    mc_bound,
)
from ..design.couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from ..design.impedance import impedance_interface, impedance_zwidth, kc_bound
from ..design.zwidth import zwidth_figures
from ..model.twoport import llewellyn
from ..model.zdomain import frequency_grid
from ..units import number
from . import tally as _form
from .claims import CLAIMS
from .log import read_log
from .present import words
from .story import boundary, fits_everywhere, near, scanned
from .tally import *  # noqa: F403 (the table's form, re-exported: its names are _form.__all__)
from .tally import as_records, evaluate, summary

__all__ = ["CLAIMS", "facts", "rows", "table_dict", "table_text", *_form.__all__]


# ---- reading the stored logs ------------------------------------------------------------------


def _value(v):
    """A scanned value: a number where it reads as one (a log column of numbers and names is
    read as text), else the name."""
    try:
        return float(v)
    except ValueError:
        return str(v)


def _fits(scan, display: str, stated: paper.Stated):
    """The hypotheses of the scan for ``display``: ``(boundaries, words)``, the boundaries in both
    environments of each (cause, value), and in words the causes that fit in both: where the
    stand-in's own conditions already fit, that, and the causes whose band reaches beyond their
    own value; else each cause's band."""
    from .fits import CAUSE_NAMES, CAUSES, base

    own = {c.parameter: c.grid[0] for c in CAUSES}  # no latency, no lag, no friction, ...
    b0 = base(display, "penalty")
    own.update(b4=b0.b4, grasp=b0.grasp)
    hyps, parts, base_fits = [], [], False
    for cause, rows_c, values in scanned(scan, display):
        hyps.extend(b for _, b in values)
        fit = [_value(value) for value, b in values if fits_everywhere(b, stated)]
        if not fit:
            continue
        unit = {"name": "", "Nspm": "N·s/m"}.get(rows_c.unit.iloc[0], rows_c.unit.iloc[0])
        name = CAUSE_NAMES.get(cause, cause)
        if cause != "cutoff" and own.get(cause) in fit:
            base_fits = True
            if fit == [own.get(cause)]:  # only its own value: nothing to say of the cause
                continue
        if isinstance(fit[0], str):
            parts.append(f"{name}: {', '.join(words(f) for f in fit)}")
        else:
            lo, hi = float(min(fit)), float(max(fit))
            span = number(lo) if lo == hi else f"{number(lo)} to {number(hi)}"
            parts.append(f"{name} {span} {unit}".strip())
    head = (
        "the stand-in's own conditions fit (no latency, no lag, no friction: the god-object "
        "solved with the coupling); so do "
        if base_fits
        else ""
    )
    return hyps, head + "; ".join(parts)


# ---- the facts: every number the claims are judged on ------------------------------------------


def _model_facts(nominal) -> dict:
    """The numbers of the model: the paper's couplings against bounds (9) and (21), the designs
    and the impedance ranges of the two displays."""
    T = nominal.sample_time
    w = frequency_grid(T, 1.0, 10_000)
    Y, Fm = nominal.twoport(w)
    Zc1 = SpringDamperCoupling(paper.KC1.value, paper.BC1.value)
    Zc2 = SpringDamperCoupling(paper.KC2.value, paper.BC1.value)
    pd = PDController(paper.KP.value, paper.KD.value)
    G = admittance_display(Y, Fm, pd.gain(w, T))
    A1 = MassDamperCoupling(paper.MC1.value, paper.BC1_ADMITTANCE.value)
    A2 = MassDamperCoupling(paper.MC2.value, paper.BC2_ADMITTANCE.value)
    Zmin_i, Zmax_i = impedance_zwidth(Y, Zc2.impedance(w, T))
    Zmin_a, Zmax_a = admittance_zwidth(G, A2.impedance(w, T))
    hindsight = nominal.replace(ground_damping=paper.B4_HINDSIGHT.value)
    return dict(
        T=T,
        Zc1=Zc1,
        A1=A1,
        pd=pd,
        ok_zc1=llewellyn(impedance_interface(Y, Zc1.impedance(w, T))).all,
        ok_zc2=llewellyn(impedance_interface(Y, Zc2.impedance(w, T))).all,
        ok_a1=llewellyn(admittance_interface(G, A1.impedance(w, T))).all,
        ok_a2=llewellyn(admittance_interface(G, A2.impedance(w, T))).all,
        d5=kc_bound(nominal, paper.BC1.value),
        d12=kc_bound(hindsight, paper.BC1.value),
        ds=kc_bound(nominal, paper.BC1.value, model="sampled"),
        da=mc_bound(nominal, pd, paper.ADMITTANCE_RATIO),
        fi=zwidth_figures(w, Zmin_i, Zmax_i),
        fa=zwidth_figures(w, Zmin_a, Zmax_a),
        w_cross=float(w[np.argmax(np.abs(Zmin_i) >= np.abs(Zmin_a))]),
    )


def _log_facts(data: Path) -> dict:
    """The numbers of the stored logs: the stand-in's boundaries as the paper describes it and
    with the explanation, and the hypotheses that give the paper's experimental numbers."""
    from .standin import EXPLANATION, PAPER_LATENCY

    hyp_i, hyp_a = read_log(data, "hypotheses_impedance"), read_log(data, "hypotheses_admittance")
    scan = read_log(data, "hypothesis_scan")
    conv = read_log(data, "convergence")
    grasp = read_log(data, "admittance_grasp")

    def boundaries(display, latency, grasp=None):
        """The boundary in the penalty and the constraint environment."""
        return [boundary(conv, display, e, latency, grasp) for e in ("penalty", "constraint")]

    kc_p, kc_c = boundaries("impedance", PAPER_LATENCY)
    kc_ep, kc_ec = boundaries("impedance", EXPLANATION)
    mc_p, mc_c = boundaries("admittance", PAPER_LATENCY, "rigid")
    fits_i, bands_i = _fits(scan, "impedance", paper.KC2)
    fits_a, bands_a = _fits(scan, "admittance", paper.MC2)
    return dict(
        explanation=EXPLANATION.describe(),
        hyp_i=hyp_i,
        hyp_a=hyp_a,
        fits_i=fits_i,
        bands_i=bands_i,
        fits_a=fits_a,
        bands_a=bands_a,
        kc_p=kc_p,
        kc_c=kc_c,
        kc_ep=kc_ep,
        kc_ec=kc_ec,
        mc_p=mc_p,
        mc_c=mc_c,
        n_close_i=int(near(hyp_i, paper.KC2).sum()),
        n_close_a=int(near(hyp_a, paper.MC2).sum()),
        grasps_a=hyp_a[near(hyp_a, paper.MC2)].grasp.unique(),
        mc_span=grasp[grasp.environment == "penalty"].mc_smallest_stable_kg,
        # does 110 kN/m oscillate, and does (31 kg, 1550) hold, in the stand-in as described and
        # with the explanation? (penalty, constraint)
        osc=[paper.KC1.value > b if np.isfinite(b) else True for b in (kc_p, kc_c)],
        osc_e=[paper.KC1.value > b for b in (kc_ep, kc_ec)],
        holds31=[np.isfinite(b) and paper.MC1.value >= b for b in (mc_p, mc_c)],
    )


def facts(data_dir) -> SimpleNamespace:
    """Every number the claims of :data:`CLAIMS` are judged on, from the device file of the
    HBFD in ``data_dir`` (checked against the paper's inputs as the claims are evaluated) and
    the stored logs, each checked against the manifest."""
    data = Path(data_dir)
    from ..io.devicefile import load_device
    from ..sim.environment import K_OBJ, M_E
    from ..sim.simulator import Setup
    from ..verify.search import verify

    nominal = load_device(data / "devices" / "hbfd.toml")
    f = SimpleNamespace(dev=nominal, **_model_facts(nominal), **_log_facts(data))
    f.v110 = verify(nominal, "impedance", f.Zc1)
    f.v31 = verify(nominal, "admittance", f.A1, controller=f.pd)
    f.probe = Setup(device=nominal, display="impedance", environment="penalty")
    f.K_OBJ, f.M_E = K_OBJ, M_E
    return f


def rows(data_dir) -> list:
    """Compute every row: :data:`CLAIMS` evaluated on the facts of ``data_dir``, the book's
    ``data/`` folder (its device file of the HBFD, checked against the paper's inputs, and the
    simulated logs), then the energy study's rows."""
    from .energy import energy_rows

    return evaluate(CLAIMS, facts(data_dir)) + energy_rows(data_dir)


def table_dict(table) -> dict:
    """The table as JSON (``fidelity --json``): its rows (:func:`as_records`) and the counts
    (:func:`summary`)."""
    return {"rows": as_records(table), "counts": summary(table)}


def table_text(table) -> str:
    """The table as text (``fidelity``): a line a row, then the counts by kind and status."""
    counts = summary(table)
    lines = [
        f"{r.status:15s} [{r.kind}] {r.item}: paper {r.paper}; ours {r.ours} ({r.reason})"
        for r in table
    ]
    if all(isinstance(n, int) for n in counts.values()):
        tally = ", ".join(f"{n} {s}" for s, n in counts.items())
    else:
        tally = "; ".join(
            f"{kind}: " + ", ".join(f"{n} {s}" for s, n in by.items() if n)
            for kind, by in counts.items()
        )
    return "\n".join(lines) + "\n" + tally
