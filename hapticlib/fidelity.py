"""The fidelity table: every figure and number of the paper beside ours.

One row per figure (5, 6, 7) and per number the paper states (the list of
``shared/paper/READING-NOTES.md``): the paper's value, ours (computed here, from the model or
from the stored simulated logs in ``data/experiments``), the tolerance, a status and one
sentence on any gap. Statuses: ``reproduced``, ``partly``, ``not reproduced``; inputs of the
model that the book uses as stated are ``reproduced`` with the note "input".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .couplings import MassDamperCoupling, SpringDamperCoupling
from .device import HBFD_DAMPING_RATIO, HBFD_ENCODER_RESOLUTION, HBFD_FORCE_RESOLUTION, hbfd
from .discretize import discrete_admittance, discrete_measured_force, frequency_grid
from .displays import (
    PDController,
    admittance_display,
    admittance_interface,
    admittance_zwidth,
    design_admittance,
    design_impedance,
    impedance_interface,
    impedance_zwidth,
    zwidth_figures,
)
from .environment import K_OBJ, M_E
from .logs import read_csv
from .twoport import llewellyn

__all__ = ["Row", "STATUSES", "rows", "summary"]

STATUSES = ("reproduced", "partly", "not reproduced")

#: Tolerance of every row that compares a simulated experiment with the paper's experiment:
#: the paper tuned its couplings by hand in coarse steps, and the stand-in is not the HBFD.
SIM_TOL = 0.20


@dataclass(frozen=True)
class Row:
    """One line of the fidelity table."""

    item: str
    paper: str
    ours: str
    tolerance: str
    status: str
    note: str

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")


def _within(x, ref, rel) -> bool:
    return abs(x / ref - 1) <= rel


def _status(ok: bool, partly: bool = False) -> str:
    return "reproduced" if ok else ("partly" if partly else "not reproduced")


def _sweep(data: Path, name: str):
    cols, r = read_csv(data / "experiments" / f"{name}.csv")
    return r[:, 0], r[:, 2] > 0


def rows(data_dir) -> list:
    """Compute every row. ``data_dir`` is the book's ``data/`` folder (for the simulated logs)."""
    from .experiments import KC_SWEEP, largest_stable, smallest_stable

    data = Path(data_dir)
    nominal = hbfd()
    T = nominal.sample_time
    w = frequency_grid(T, 1.0, 10_000)
    Y = discrete_admittance(nominal, w)
    Zc1, Zc2 = SpringDamperCoupling(110e3, 100.0), SpringDamperCoupling(50e3, 100.0)
    pd = PDController(50e3, 100.0)
    G = admittance_display(Y, discrete_measured_force(nominal, w), pd.gain(w, T))
    A1, A2 = MassDamperCoupling(31.0, 1550.0), MassDamperCoupling(8.0, 400.0)
    ok_zc1 = llewellyn(impedance_interface(Y, Zc1.impedance(w, T))).all
    ok_zc2 = llewellyn(impedance_interface(Y, Zc2.impedance(w, T))).all
    ok_a1 = llewellyn(admittance_interface(G, A1.impedance(w, T))).all
    ok_a2 = llewellyn(admittance_interface(G, A2.impedance(w, T))).all
    d5 = design_impedance(nominal, 100.0)
    d12 = design_impedance(nominal.replace(ground_damping=1.2), 100.0)
    da = design_admittance(nominal, pd, 50.0)
    Zmin_i, Zmax_i = impedance_zwidth(Y, Zc2.impedance(w, T))
    Zmin_a, Zmax_a = admittance_zwidth(G, A2.impedance(w, T))
    fi, fa = zwidth_figures(w, Zmin_i, Zmax_i), zwidth_figures(w, Zmin_a, Zmax_a)
    w_cross = float(w[np.argmax(np.abs(Zmin_i) >= np.abs(Zmin_a))])

    kc_p = largest_stable(*_sweep(data, "impedance_sweep_penalty"))
    kc_c = largest_stable(*_sweep(data, "impedance_sweep_constraint"))
    mc_p = smallest_stable(*_sweep(data, "admittance_sweep_penalty"))
    mc_c = smallest_stable(*_sweep(data, "admittance_sweep_constraint"))
    kp_vals, kp_stable = _sweep(data, "impedance_sweep_penalty")
    kc_vals_c, kc_stable_c = _sweep(data, "impedance_sweep_constraint")
    at110 = (bool(kp_stable[np.argmin(abs(kp_vals - 110e3))]), bool(kc_stable_c[np.argmin(abs(kc_vals_c - 110e3))]))
    top = float(KC_SWEEP[-1])
    fmt_kc = (lambda v: f"> {top / 1e3:.0f}" if v == top else f"{v / 1e3:.0f}")

    R = []
    # ---- figures
    R.append(Row("Fig. 5: bound (9) with Re(1/Z_c1), Re(1/Z_c2)", "Z_c1 just above the bound, Z_c2 above it",
                 f"regenerated; both above the bound: {ok_zc1 and ok_zc2}", "qualitative",
                 _status(ok_zc1 and ok_zc2), "impedance chapter; frequency axis 1 rad/s to Nyquist (the paper's is not stated)"))
    R.append(Row("Fig. 6: impedance range of both displays", "same upper bound; lower bounds similar",
                 f"regenerated; |Z_max| ratio at 1 rad/s {abs(Zmax_a[0] / Zmax_i[0]):.4f}", "1e-3",
                 _status(abs(abs(Zmax_a[0] / Zmax_i[0]) - 1) < 1e-3), "admittance chapter"))
    R.append(Row("Fig. 7: bound (21) with Re Z_c1, Re Z_c2", "Z_c1 just above the bound, Z_c2 (experiment) shown",
                 f"regenerated; Z_c1 above the bound: {ok_a1}; Z_c2 below it somewhere: {not ok_a2}", "qualitative",
                 _status(ok_a1 and not ok_a2), "admittance chapter"))
    # ---- model inputs
    R.append(Row("HBFD masses m1..m4", "0.2, 2.3, 2.0, 0.5 kg", ", ".join(f"{m:g}" for m in nominal.masses) + " kg", "exact",
                 _status(nominal.masses == (0.2, 2.3, 2.0, 0.5)), "input, data/devices/hbfd.toml"))
    R.append(Row("HBFD stiffnesses k1..k3 (worst case)", "130, 84, 874 kN/m", ", ".join(f"{k / 1e3:g}" for k in nominal.stiffness) + " kN/m",
                 "exact", _status(nominal.stiffness == (130e3, 84e3, 874e3)), "input"))
    R.append(Row("damping ratio of the flexible elements, eq. (28)", "0.1",
                 f"{HBFD_DAMPING_RATIO:g}: b = " + ", ".join(f"{b:.1f}" for b in nominal.damping) + " N*s/m", "exact",
                 _status(HBFD_DAMPING_RATIO == 0.1), "input; the paper gives no b_i values"))
    R.append(Row("rigid-body damping b4", "5.0 N*s/m", f"{nominal.ground_damping:g} N*s/m", "exact",
                 _status(nominal.ground_damping == 5.0), "input"))
    R.append(Row("sample period T", "1.0 ms", f"{T * 1e3:g} ms", "exact", _status(T == 1e-3), "input"))
    R.append(Row("encoder / force resolution", "0.015 mm / 0.05 N",
                 f"{HBFD_ENCODER_RESOLUTION * 1e3:g} mm / {HBFD_FORCE_RESOLUTION:g} N", "exact",
                 _status(HBFD_ENCODER_RESOLUTION == 0.015e-3 and HBFD_FORCE_RESOLUTION == 0.05), "input of the simulator"))
    R.append(Row("k_obj, m_e of the environments", "500 kN/m, 0.02 kg", f"{K_OBJ / 1e3:g} kN/m, {M_E:g} kg", "exact",
                 _status(K_OBJ == 500e3 and M_E == 0.02), "input of the simulator"))
    # ---- impedance display
    R.append(Row("k_c1 with b_c1 = 100 'just barely' meets (9)", "110 kN/m",
                 f"largest k_c {d5.kc_max / 1e3:.1f} kN/m; 110 meets (9): {ok_zc1}", "110 <= ours <= 121",
                 _status(ok_zc1 and 110e3 <= d5.kc_max <= 1.1 * 110e3), "the paper's value is hand-iterated in round steps"))
    R.append(Row("design with b4 = 1.2 N*s/m", "50 kN/m", f"{d12.kc_max / 1e3:.1f} kN/m", "5 %",
                 _status(_within(d12.kc_max, 50e3, 0.05)), "strictly, 50 kN/m slightly violates (9) with b4 = 1.2"))
    R.append(Row("k_max, rigid object, Z_c2", "24.5 kN/m", f"{fi.k_max / 1e3:.2f} kN/m", "1 %",
                 _status(_within(fi.k_max, 24.5e3, 0.01)), "the coupling in series with the device's springs"))
    R.append(Row("b_min, free motion, impedance display", "5 N*s/m", f"{fi.b_min:.2f} N*s/m", "2 %",
                 _status(_within(fi.b_min, 5.0, 0.02)), "the open-loop b4"))
    R.append(Row("free-motion inertia, impedance display", "~5 kg", f"{fi.m_min:.2f} kg", "5 %",
                 _status(_within(fi.m_min, 5.0, 0.05)), "the device's total mass"))
    R.append(Row("experimental k_c2 (largest stable, worst case)", "50 kN/m",
                 f"{fmt_kc(kc_p)} / {fmt_kc(kc_c)} kN/m (penalty / constraint)", f"{SIM_TOL:.0%}",
                 _status(_within(kc_p, 50e3, SIM_TOL) and _within(kc_c, 50e3, SIM_TOL),
                         partly=_within(kc_p, 50e3, SIM_TOL) or _within(kc_c, 50e3, SIM_TOL)),
                 "stand-in, hardest push, 'stable and oscillation-free' as the paper tuned; the implementation delay "
                 "sets the limit"))
    R.append(Row("k_c1 = 110 kN/m oscillates, both environments", "oscillates",
                 f"stable in simulation: {at110[0]} / {at110[1]}", "qualitative", _status(not any(at110)),
                 "after a hard push; after a soft one the assumed friction absorbs the release"))
    # ---- admittance display
    R.append(Row("smallest (m_c1, b_c1) meeting (21), b_c/m_c = 50", "31 kg, 1550 N*s/m",
                 f"{da.mc_min:.2f} kg, {da.bc_min:.0f} N*s/m", "10 %",
                 _status(_within(da.mc_min, 31.0, 0.10), partly=_within(da.mc_min, 31.0, 0.25)),
                 f"a {1 - da.mc_min / 31.0:.0%} gap we could not explain; a boundary curve, not one pair (lightest off this ratio)"))
    R.append(Row("(31 kg, 1550) 'just exceeds' the bound", "meets (21)", f"meets (21): {ok_a1}", "qualitative",
                 _status(ok_a1), "admittance chapter"))
    from .experiments import admittance_worst_case
    from .simulator import simulate, stability_verdict

    held = [stability_verdict(simulate(admittance_worst_case(env), [31.0, 1550.0], progress=False), after=0.5)[0].stable
            for env in ("impedance", "admittance")]
    R.append(Row("(31 kg, 1550) implemented: stable in the worst case, both environments", "stable",
                 f"stable in simulation: {held[0]} / {held[1]}", "qualitative", _status(all(held)), "simulated stand-in"))
    R.append(Row("PD k_p = 50 kN/m, k_d = 100: same upper bound", "same as impedance display",
                 f"k_max {fa.k_max / 1e3:.2f} vs {fi.k_max / 1e3:.2f} kN/m", "1e-3", _status(_within(fa.k_max, fi.k_max, 1e-3)),
                 "K_d(z) = Z_c2(z): an identity"))
    R.append(Row("free motion, admittance display", "~0 N*s/m, ~8 kg", f"{fa.b_min:.2f} N*s/m, {fa.m_min:.2f} kg", "0.5 N*s/m; 5 %",
                 _status(abs(fa.b_min) < 0.5 and _within(fa.m_min, 8.0, 0.05)), "values at 1 rad/s"))
    R.append(Row("impedance display lower |Z_min| in 1-100 rad/s", "1 to 100 rad/s", f"1 to {w_cross:.0f} rad/s", "qualitative",
                 _status(w_cross >= 100, partly=w_cross >= 10), "above, the device's anti-resonance lifts its Z_min"))
    R.append(Row("experimental (m_c2, b_c2), smallest stable, worst case", "8 kg, 400 N*s/m",
                 f"{mc_p:.1f} / {mc_c:.1f} kg (penalty / constraint)", f"{SIM_TOL:.0%}",
                 _status(_within(mc_p, 8.0, SIM_TOL) and _within(mc_c, 8.0, SIM_TOL)),
                 "with the rigid grasp preset; it depends on the grasp model (1.5 kg with the loose one)"))
    return R


def summary(table) -> dict:
    """Counts per status."""
    return {s: sum(r.status == s for r in table) for s in STATUSES}
