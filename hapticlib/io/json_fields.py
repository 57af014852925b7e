"""The JSON and CSV the command line writes, documented: every field of each verb's JSON object
(the result's own ``to_dict()``: :class:`~hapticlib.verify.checked_results.CheckedDesign`,
``CheckedReport``, ``CheckedVerification``, :class:`~hapticlib.verify.maps.StableMap`,
:class:`~hapticlib.sim.verdict.Verdict`, :class:`~hapticlib.sim.passivity.Observation`) with
its unit, and the map's CSV columns.

The one place they are documented: each verb's ``--help`` lists them
(:mod:`hapticlib.cli.fields`), and ``tests/test_cli.py`` checks that it lists exactly the fields
its JSON has. Plain text, no numpy: ``--help`` imports this and nothing heavy.
"""

from __future__ import annotations

__all__ = ["JSON_FIELDS", "MAP_COLUMNS"]

_TERM = "{grasp {mass kg, damping N·s/m, stiffness N/m}, environment, k_wall N/m, m_o kg, k_o N/m}"
_MARGINS = (
    f"counterexample {_TERM} (a termination the margins' searches found that breaks the coupling "
    "its own verification passed, which is then not verified; null otherwise), "
    "gain_margin (a factor: impedance display, the factor by which k_c can grow, b_c fixed; "
    "admittance display, the factor by which m_c can shrink, b_c fixed; below 1: unstable, the "
    "factor to apply to reach the largest stable gain; null without a verification), "
    "gain_margin_beyond (bool: beyond the search's range, 10⁻⁴ to 10⁴; gain_margin is then the "
    f"range's end), gain_margin_termination {_TERM} (the first unstable, just past the margin), "
    "delay_margin_samples (samples: the extra latency at the actuator tolerated beyond the "
    "configured one, fractional; negative: the latency that must go; null if none helps), "
    "delay_margin_beyond (bool: stable up to 20 samples in all), delay_margin_termination "
    f"{_TERM}"
)
_LOOP = (
    "velocity {kind (difference, lowpass, butterworth or average), cutoff_hz (Hz; null), samples "
    "(null)} (the velocity the coupling's damper uses), actuator_lag_s (s)"
)
_CHECKS = (
    "max_pole (largest |pole| of the display's two-port), precondition (bool), verified (bool; "
    f"null without a chain), worst_radius (largest spectral radius found), worst_termination "
    f"{_TERM}, checked (loops searched), passive (bool: the interface two-port on the sampled "
    "model, with the velocity filter), passive_closed_form (one-mass devices), delay "
    "{actuator_samples, environment_samples}, " + _LOOP + ", " + _MARGINS
)
_CLAIMS = (
    "guarantee_method (llewellyn: eq. (9)/(21) on the sampled two-port with the latency; "
    "colgate-schenkel: a one-mass device), guarantee_converged (bool: false, the bound at the "
    "grid's lower edge, not an answer), guarantee_digits (null where not converged), "
    "guarantee_reason (why there is none, or why it is not an answer), searched_family (the "
    "terminations searched), searched_reason (why not searched), claim (the printed value's: "
    "guaranteed, searched or bound), digits (significant digits; null where the bound has not "
    "converged)"
)
#: The JSON fields of each verb, with their units (listed in --help).
JSON_FIELDS = {
    "design impedance": "device, display, model, kc_max (N/m) of the model's design, bc (N·s/m), "
    "kc_guaranteed (N/m: stable for EVERY passive termination; null where none), kc_searched "
    "(N/m: the exact loop's largest stable against the family searched; null without a chain), "
    + _CLAIMS
    + ", feasible, hint, w_bind (rad/s), uncertainty (relative), converged, certified_from "
    "(rad/s), wmin (rad/s), n, " + _CHECKS,
    "design admittance": "device, display, model, mc_min (kg) of the model's design, bc_min "
    "(N·s/m), ratio (1/s), kp (N/m), kd (N·s/m), mc_guaranteed (kg: stable for EVERY passive "
    "termination; null where none), mc_searched (kg: the exact loop's smallest stable against "
    "the family searched; null without a chain), " + _CLAIMS + ", feasible, hint, w_bind (rad/s), "
    "uncertainty, converged, certified_from (rad/s), wmin (rad/s), n, " + _CHECKS,
    "zwidth": "device, display, unconditionally_stable (bool), k_max (N/m), b_min (N·s/m), m_min "
    "(kg), k_max_uncertainty, b_min_uncertainty, m_min_uncertainty (relative), w0 (rad/s), the "
    "gains, " + _CHECKS,
    "verify": "device, display, the gains, stable (bool), " + _MARGINS + ", worst_radius "
    f"(largest spectral radius found), worst_termination {_TERM}, checked, delay "
    "{actuator_samples, environment_samples}, " + _LOOP,
    "map": "device, display, out, png (null without --png), seconds (s), points (couplings per "
    "map), family (the terminations searched), columns (of the CSV), maps [{velocity (text: "
    "difference, lowpass:FC, ...), delay {actuator_samples, environment_samples}, actuator_lag_s "
    "(s), stable_points, checked (loops evaluated), boundary [{b_c_Nspm (N·s/m) or ratio_per_s "
    "(1/s), k_c_max_Npm (N/m: the largest stable k_c of the row; null if none) or m_c_min_kg "
    "(kg: the smallest stable m_c)}]}]",
    "response": "device, model, wmin (rad/s), n, out, measured_force (bool)",
    "simulate": "scenario, display, environment, the gains, verdict (stable, limit cycle, "
    "unstable or not excited), stable (bool), reason, growth_rate (1/s), growth_rate_se (1/s), "
    "doubling_time_s (s), amplitude_m (m), amplitude_counts, frequency_hz (Hz), level_m (m), "
    "oscillation_free (bool), threshold_m (m), excite (text: of a trial not excited, what was "
    "seen and what would excite it; null otherwise), energy {actuator, human: {observed_J, true_J, "
    "min_observed_J, min_true_J} (J)}, samples, duration (s), after (s), window (s), delay "
    "{actuator_samples, environment_samples}, " + _LOOP + ", out",
    "fidelity": "rows [{item, kind, status, paper, ours, tolerance, reason, see}], counts {kind: "
    "{status: n}}",
    "observe": "file, port, force (the column observed, and any latency applied), position, "
    "pairing (held, trapezoid or logged), passive (bool), energy_min (J), t_min_s (s), "
    "first_active_s (s; null if passive), energy_final (J), exchanged (J; null from an E_obs "
    "column), eps (J), source (signals or E_obs), from_s (s), true_final (J), true_min (J), "
    "disagreement (J: the largest |observed - true|; these three null without the simulator's "
    "W_act or W_hum)",
    "experiments regenerate": "check (bool), identical, within_tolerance (lists of files), differ "
    "{file: why}; or written (list)",
}


#: The map's CSV columns, with their units (its --help lists them).
MAP_COLUMNS = (
    "CSV columns (--out), one row per coupling and map: k_c_Npm (N/m) or m_c_kg (kg), b_c_Nspm "
    "(N·s/m), ratio_per_s (1/s; admittance display with --ratio), worst_radius (the largest "
    "spectral radius found: below 1 stable), stable (1 or 0), evidence (search: the coupling's "
    "own verification decided; counterexample: a termination found at another coupling of its "
    "row breaks it), velocity_filter (difference, lowpass, butterworth or average), "
    "velocity_cutoff_hz (Hz; nan), velocity_samples (nan), delay_actuator_samples (samples), "
    "delay_environment_samples (samples), actuator_lag_s (s)."
)
