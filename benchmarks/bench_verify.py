"""Benchmark: one verification of one design in the exact sampled loop, and one exact design.

Run on demand from the repository root: ``python benchmarks/bench_verify.py``.

1. ``hapticlib.verify.search.verify`` on the default family of passive terminations (the grid of
   grasps against every environment, then the pattern search from the worst), for the HBFD's
   impedance display (k_c = 50 kN/m, b_c = 100 N*s/m) and admittance display (PD 50 kN/m,
   100 N*s/m; m_c = 31 kg, b_c = 1550 N*s/m). Baseline in the same process: the grid's
   terminations evaluated one loop at a time (``termination_radii`` on one termination per
   call, no batching), which must give the same worst grid radius. Target: the batched
   verification at most 0.25x the one-at-a-time grid (43 ms and 50 ms against about 0.7 s, on
   2026-12-24 at a load of 0.6 on the 2 cores: see ``benchmarks/README.md``).
   The same verification against its floor (issue 35, item 2): one ``numpy.linalg.eigvals``
   call per matrix size over every loop matrix that verification assembles, timed in the same
   run, the two in turn (``PAIRS`` pairs: the figure is the median of the pairs' ratios, each
   two runs made a moment apart, so that a drift of the machine's speed moves both). Target:
   at most 1.3x. The verification is timed with the discretized grasps kept from
   an earlier one (as a design's verifications run, ``hapticlib.verify.search_loops._PLANTS``) and,
   printed beside it, with none kept (a first verification in a fresh process).
2. ``hapticlib.verify.checked.impedance_design`` with the default model (the exact loop's own
   design: a bisection whose steps are mostly known from a bracket verified at its two ends,
   then the printed value verified again, its margins, its guarantee) against one
   verification. Target: at most 5 verifications' time (issue 35, item 1).

Figures and the load they were measured under: ``benchmarks/README.md``.

Exit status 1 if a target is missed or the two routes disagree on the worst grid radius.
"""

import itertools
import statistics
import sys
import time

import numpy as np

import hapticlib.verify.search_loops as search  # the batched loops: their assembly and plant store
from hapticlib.design.couplings import (
    MassDamperCoupling,
    PDController,
    SpringDamperCoupling,
)
from hapticlib.model.device import hbfd
from hapticlib.verify.checked import impedance_design
from hapticlib.verify.search import DEFAULT_FAMILY, Termination, termination_radii, verify

TARGET_BATCH = 0.25
TARGET_FLOOR = 1.3
TARGET_DESIGN = 5.0
PAIRS = 15  # the verification and its floor, in turn


def loop_matrices_of(fn):
    """Every loop matrix ``fn`` assembles (the search's own assembly, recorded)."""
    got, orig = [], search._assemble

    def record(*a, **k):
        A = orig(*a, **k)
        got.append(A)
        return A

    search._assemble = record
    try:
        fn()
    finally:
        search._assemble = orig
    return got


def eigvals_floor(mats, repeat=5):
    """One ``numpy.linalg.eigvals`` call per matrix size over ``mats``: its best time, and how
    many matrices of which sizes."""
    by_size = {}
    for A in mats:
        by_size.setdefault(A.shape[-1], []).append(A)
    stacks = [np.concatenate(v) for v in by_size.values()]
    t, _ = best(lambda: [np.linalg.eigvals(S) for S in stacks], repeat)
    return t, {m: sum(a.shape[0] for a in v) for m, v in sorted(by_size.items())}


def in_turn(run, mats, pairs):
    """The verification and its floor timed in turn, ``pairs`` times (one warm-up each), so that
    each ratio compares two runs made a moment apart while the machine's speed drifts:
    ``(verification, floor, ratio)`` as medians (the ratio's over the pairs), the last
    verification and the floor's matrix sizes."""
    run()
    eigvals_floor(mats, repeat=1)
    tv, tf = [], []
    for _ in range(pairs):
        t0 = time.perf_counter()
        v = run()
        tv.append(time.perf_counter() - t0)
        t, sizes = eigvals_floor(mats, repeat=1)
        tf.append(t)
    ratio = statistics.median(a / b for a, b in zip(tv, tf, strict=True))
    return statistics.median(tv), statistics.median(tf), ratio, v, sizes


def grid_terminations(family=DEFAULT_FAMILY):
    """The family's grid: every grasp against every environment (each wall, each object)."""
    out = []
    grasps = list(itertools.product(family.mass, family.damping, family.stiffness))
    for env in family.environments:
        for m, b, k in grasps:
            if env == "wall":
                out += [Termination(m, b, k, env, k_wall=kw) for kw in family.walls]
            elif env == "object":
                out += [Termination(m, b, k, env, m_o=mo, k_o=ko) for mo, ko in family.objects]
            else:
                out.append(Termination(m, b, k, env))
    return out


def one_at_a_time(device, display, coupling, controller, terminations):
    return max(
        float(termination_radii(device, display, coupling, [t], controller=controller)[0])
        for t in terminations
    )


def batched_grid(device, display, coupling, controller, terminations):
    return float(
        termination_radii(device, display, coupling, terminations, controller=controller).max()
    )


def best(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return min(times), value


def main() -> int:
    d = hbfd()
    cases = (
        ("impedance", SpringDamperCoupling(50e3, 100.0), None),
        ("admittance", MassDamperCoupling(31.0, 1550.0), PDController(50e3, 100.0)),
    )
    ok = True
    t_verify_imp = None
    for display, coupling, pd in cases:
        terms = grid_terminations()
        sample = terms[:: max(1, len(terms) // 300)]  # the baseline on a sample of the grid
        t_one, r_one = best(
            lambda a=(d, display, coupling, pd, sample): one_at_a_time(*a), repeat=1
        )
        t_one_all = t_one * len(terms) / len(sample)  # the whole grid at that rate
        r_grid = batched_grid(d, display, coupling, pd, sample)
        run = lambda a=(display, coupling, pd): verify(d, a[0], a[1], controller=a[2])  # noqa: E731
        search._PLANTS.clear()
        search._GRIDS.clear()
        t_cold, _ = best(run, repeat=1)  # nothing discretized yet
        mats = loop_matrices_of(run)
        t_v, t_floor, floor_ratio, v, sizes = in_turn(run, mats, PAIRS)
        agree = abs(r_grid - r_one) <= 1e-12 * max(1.0, abs(r_one))
        ratio = t_v / t_one_all
        good = agree and ratio <= TARGET_BATCH and floor_ratio <= TARGET_FLOOR
        ok &= good
        if display == "impedance":
            t_verify_imp = t_v
        print(
            f"{display}: verify {t_v * 1e3:.0f} ms ({v.checked} loops, "
            f"worst radius {v.worst_radius:.6f}); the grid one loop at a time "
            f"{t_one_all * 1e3:.0f} ms: {ratio:.2f}x (target <= {TARGET_BATCH:g}x); "
            f"batched and one-at-a-time agree on {len(sample)} terminations: "
            f"{'yes' if agree else 'NO'}; its floor, eigvals of its {sum(sizes.values())} "
            f"loop matrices (sizes {min(sizes)}-{max(sizes)}) in one call a size, "
            f"{t_floor * 1e3:.0f} ms: {floor_ratio:.2f}x (target <= {TARGET_FLOOR:g}x): "
            f"{'yes' if floor_ratio <= TARGET_FLOOR else 'NO'}; the first verification, "
            f"nothing discretized yet, {t_cold * 1e3:.0f} ms"
        )
    t_d, design = best(lambda: impedance_design(d, 100.0), repeat=3)
    r = t_d / t_verify_imp
    good = r <= TARGET_DESIGN and design.verified
    ok &= good
    print(
        f"exact design at b_c = 100 N*s/m: {t_d:.2f} s for k_c = "
        f"{design.value / 1e3:g} kN/m (verified: {design.verified}): {r:.1f} "
        f"verifications' time (target <= {TARGET_DESIGN:g}): {'yes' if good else 'NO'}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
