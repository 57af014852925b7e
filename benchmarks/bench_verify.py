"""Benchmark: one verification of one design in the exact sampled loop (target: at most 1 s).

Run on demand from the repository root: ``python benchmarks/bench_verify.py``.

``hapticlib.sim.exact.verify`` on the default family of passive terminations (175 grasps x 9
environments, then a local refinement), for the HBFD's impedance display (k_c = 50 kN/m,
b_c = 100 N*s/m) and admittance display (PD 50 kN/m, 100 N*s/m; m_c = 31 kg, b_c =
1550 N*s/m). Baseline, in the same process: the same grid evaluated one loop at a time (one
discretization and one eigenvalue problem per termination, no batching), which the batched
search must agree with. Exit status 1 if a verification takes more than 1 s or the two
disagree on the worst grid radius.
"""

import itertools
import sys
import time

import numpy as np

from hapticlib.design.couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from hapticlib.model.device import hbfd
from hapticlib.sim.exact import DEFAULT_FAMILY, loop_matrices, loop_radius, translation, verify

TARGET_S = 1.0


def one_at_a_time(device, display, coupling, controller):
    """The worst radius over the default grid, loop by loop."""
    worst = -1.0
    f = DEFAULT_FAMILY
    for env in f.environments:
        walls = f.walls if env == "wall" else (5e5,)
        t = translation(device, display, env) if env.startswith("free") else None
        for k_wall, (m, b, k) in itertools.product(walls, itertools.product(f.mass, f.damping, f.stiffness)):
            A = loop_matrices(device, display, env, coupling, controller=controller, mass=m, damping=b, stiffness=k,
                              k_wall=k_wall)[0]
            worst = max(worst, loop_radius(A, t)[0])
    return worst


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> int:
    d = hbfd()
    pd = PDController(50e3, 100.0)
    ok = True
    for display, coupling, ctrl in (("impedance", SpringDamperCoupling(50e3, 100.0), None),
                                    ("admittance", MassDamperCoupling(31.0, 1550.0), pd)):
        t, v = best(lambda: verify(d, display, coupling, controller=ctrl))
        t_grid, v_grid = best(lambda: verify(d, display, coupling, controller=ctrl, refine=0))
        t_base, worst = best(lambda: one_at_a_time(d, display, coupling, ctrl), repeat=1)
        agree = bool(np.isclose(v_grid.worst_radius, worst, rtol=1e-9))
        ok &= t <= TARGET_S and agree
        print(f"{display} display, {coupling}: {v.checked} loops in {t:.3f} s (target <= {TARGET_S:g} s): "
              f"{'yes' if t <= TARGET_S else 'NO'}; verdict {'stable' if v.stable else 'UNSTABLE'}, worst radius "
              f"{v.worst_radius:.6f}")
        print(f"  grid alone {t_grid:.3f} s; one loop at a time {t_base:.2f} s ({t_base / t_grid:.0f}x); same worst grid "
              f"radius: {'yes' if agree else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
