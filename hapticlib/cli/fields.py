"""What each verb's ``--help`` says besides its options: what the verb and display do, its
exit statuses, and the fields of its JSON and CSV (documented in one place,
:mod:`hapticlib.io.json_fields`). Plain text, no numpy."""

from __future__ import annotations

from ..io.json_fields import JSON_FIELDS, MAP_COLUMNS

__all__ = ["JSON_FIELDS", "MAP_COLUMNS", "EXIT", "EXITS", "epilog", "ABOUT"]

EXIT = (
    "exit status: 0 every check held (stable, verified), 1 a check failed (unstable, not verified, "
    "no coupling), 2 bad input"
)


#: A verb's own exit statuses, where they say more than :data:`EXIT`.
EXITS = {
    "simulate": "exit status: 0 every check held (the trial is stable), 1 a check failed (it is "
    "not shown stable: a limit cycle, unstable, or not excited, where nothing moved the loop and "
    "there is no verdict; the JSON's verdict tells them apart), 2 bad input",
    "observe": "exit status: 0 every check held (the port stayed passive), 1 a check failed (it "
    "generated energy), 2 bad input",
    "map": "exit status: 0 the map was written (whatever it shows), 2 bad input",
}


def epilog(verb: str) -> str:
    """A verb's ``--help`` epilog: its CSV columns (``map``), JSON fields and exit statuses."""
    csv = MAP_COLUMNS + " " if verb == "map" else ""
    return (
        f"{csv}JSON fields (--json): {JSON_FIELDS[verb]}. {EXITS.get(verb, EXIT)}. Errors under "
        "--json are a JSON object on stderr."
    )


#: Each verb's (and display's) ``(help, description)``: what it does, for its ``--help``.
ABOUT = {
    "": (
        None,
        "Virtual coupling design and impedance range (Z-width) of haptic displays, after Adams, "
        "Moreyra & Hannaford (1998). SI units: N/m, N·s/m, kg, rad/s. " + EXIT + ".",
    ),
    "design": (
        "design the virtual coupling for a device",
        "Design the stiffest spring-damper k_c (N/m) for a damping b_c (N·s/m) on an impedance "
        "display, or the lightest mass-damper m_c (kg), b_c (N·s/m) on an admittance display, and "
        "check it in the exact sampled loop. Every design states two claims: guaranteed (stable "
        "for EVERY passive termination: eq. (9) or (21) on the sampled two-port with the latency, "
        "or Colgate-Schenkel for one mass) and searched (stable against the family of "
        "terminations the exact loop's search tried), and the printed coupling's gain and delay "
        "margins (see verify --help).",
    ),
    "zwidth": (
        "stability verdict and impedance range of a coupling",
        "Check a coupling for unconditional stability (Llewellyn, eq. 1) on a discrete model and "
        "in the exact sampled loop, and report the impedance range: k_max (N/m), b_min (N·s/m), "
        "m_min (kg) at the lowest grid frequency.",
    ),
    "verify": (
        "check a coupling in the exact sampled loop against passive terminations",
        "Search passive terminations (human grasps m_H (kg), b_H (N·s/m), k_H (N/m) up to 10 kg, "
        "1000 N·s/m, 10⁷ N/m; a pinned object, free motion, spring walls, resonant objects), "
        "refined continuously, for the worst exact sampled loop: below a spectral radius of 1 is "
        "stable. Leads with the margins, each by bisection to 3 significant digits: the gain "
        "margin (impedance display: the factor by which k_c can grow, b_c fixed; admittance "
        "display: the factor by which m_c can shrink, b_c fixed; below 1 the coupling is "
        "unstable and the margin is the factor to apply) and the delay margin (the extra "
        "latency at the actuator, in samples, the loop tolerates beyond --delay), each with the "
        "termination that goes unstable first. A search, not a proof: the margins are against "
        "the same terminations.",
    ),
    "response": (
        "write a device's discrete two-port response as a CSV",
        "Write the discrete two-port of a device in the format a device file's 'response' key "
        "reads: w_rad_per_s, then the real and imaginary parts of Y11, Y12, Y21, Y22 ([v_h, -v_d] "
        "per [F_h, F_d], m/(N·s)) and, with a load cell, of F_meas per F_h and per F_d. A "
        "measured response is written on its own grid.",
    ),
    "simulate": (
        "simulate one trial of a scenario file, write its log, judge stability",
        "Simulate one trial of a scenario file (see data/scenarios/README.md) and write its log, "
        "one row a sample (positions in m, velocities in m/s, forces in N, energy in J). Prints "
        "the stability verdict (the growth rate in 1/s of the handle's oscillation after the "
        "event) and the paper's tuning criterion, oscillation-free (the last window's "
        "peak-to-peak within 20 encoder counts; printed in mm).",
    ),
    "map": (
        "the stable region of the design plane, each coupling verified in the exact loop",
        "Verify every coupling of a grid of the design plane in the exact sampled loop, as verify "
        "does (the same family of passive terminations, grid and refinement), for each velocity "
        "estimator and latency given, and write the map (CSV) and, with --png, a figure of the "
        "stable region's boundary for each. An axis is LO:HI:N (evenly spaced), LO:HI:N:log "
        "(geometrically) or one value. A search, not a proof, point by point.",
    ),
    "map impedance": ("impedance display", "Impedance display: k_c (N/m) by b_c (N·s/m)."),
    "map admittance": (
        "admittance display",
        "Admittance display: m_c (kg) by b_c (N·s/m), or by the ratio b_c/m_c (1/s), with the PD "
        "loop --kp, --kd.",
    ),
    "fidelity": (
        "the paper's figures and numbers beside ours (the fidelity table)",
        "Every figure and number of the paper beside this reproduction's: its kind (figure, "
        "derived, experiment, input, consistency), status, tolerance and the reason for a gap; "
        "computed from the model and from the stored logs.",
    ),
    "observe": (
        "the passivity observer on a log: where the loop generated energy",
        "The passivity observer (Hannaford and Ryu 2002) on a time-series log (the output of "
        "simulate, or a trace in data/experiments): E(k) = sum_{j<k} f(j) (x(j+1) - x(j)), the "
        "work the force that acted over each sample did on the port's displacement over it, "
        "known at sample k. Prints its lowest value, when it first went below -eps, whether the "
        "port stayed passive and, where the log holds it, the simulator's true port work beside "
        "it. The actuator port: the force the actuator applied (F_act; in a log of commands, "
        "F_cmd and --delay) and the encoder's position (from v_d): the energy into the virtual "
        "side. The human port: the load cell F_meas and the handle position x_h, paired by the "
        "trapezoid (the force is sampled, not held).",
    ),
    "experiments": (
        "regenerate or check the simulated experiment logs in data/",
        "The experiments of section VI on the simulated stand-in for the HBFD.",
    ),
    "experiments regenerate": (
        "rewrite every log (or --check them) from code",
        "Recompute every experiment log (CSV, JSON sidecar, data/MANIFEST.json with sha256 "
        "checksums). With --check nothing is written: each stored file is compared with a fresh "
        "computation, byte for byte or under its log's cross-platform contract (data/README.md); "
        "exit 1 naming every file that meets neither.",
    ),
}
for _display, _text in (
    ("impedance", "largest k_c (N/m) for a given b_c (N·s/m)"),
    ("admittance", "smallest m_c (kg) along b_c/m_c = ratio"),
):
    ABOUT[f"design {_display}"] = (
        _text,
        f"{_display.capitalize()} display: the {_text}. With --model exact (the default) the "
        "largest (smallest) coupling the exact sampled loop verifies with the latency; with "
        "sampled or eq2 the bound of eq. (9) (21) on that discrete model.",
    )
    for _verb in ("zwidth", "verify"):
        ABOUT[f"{_verb} {_display}"] = (
            f"{_display} display",
            f"{_display.capitalize()} display with the coupling (and PD loop) given.",
        )
