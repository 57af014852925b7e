"""Benchmark: the fast paths of the layout issue, each a ratio measured in one process.

Run on demand (not collected by pytest)::

    python benchmarks/bench_responses.py

1. **Responses.** The HBFD's discrete two-port of eq. (2) and its measured force on a
   10^4-point grid, ``hapticlib.model.kinds.discrete_twoport`` (one O(n) recursion per
   frequency, vectorized), against python-control's ``frequency_response`` of the same model:
   the continuous state space of eqs. (25)-(27) (``tests/helpers.py::state_space``),
   mapped by ``control.c2d(..., 'tustin')``, for the velocity outputs with the load cell, the
   position outputs and the load cell's integral (the actuator column of eq. 2 is divided by
   s), on the same grid. Target: at least 150x faster; both routes agree to
   1e-9.
2. **Long chains.** The same responses of a 64-mass chain against a 4-mass chain. Target:
   at most 12x the time (the work grows as the number of masses, not its cube; the recursion
   is streamed, so no per-mass arrays are allocated and faulted in again between blocks).
3. **Start-up.** ``python -m hapticlib --version`` (the command line's imports) as a whole
   process against ``python -c "import numpy"``, run in turn, the ratio taken pair by pair.
   Target: at most 1.0x (the command line imports no numpy before a verb runs; an earlier
   baseline that also imported scipy hid the numpy that ``--version`` imported then).
   ``benchmarks/bench_startup.py`` measures ``--help`` and ``simulate`` the same way.
4. **A design end to end.** ``python -m hapticlib design impedance data/devices/hbfd.toml --bc
   100`` (the default model: the exact loop's own design, a bisection of verifications, and
   the printed value verified again) against ``python -c "import numpy, scipy.linalg"``.
   Target: at most 10x (0.94 s, 3.6x, on 2026-12-24 at a load of 3 on the 2 cores: see
   ``benchmarks/README.md``).
5. **Long chains on the sampled model** (issue 35, item 4). The sampled model's two-port and
   measured force of a 256-mass chain against eq. (2)'s, on the same 10^4-point grid, timed in
   turn. Target: at most 4x (the modes from the chain's tridiagonal structure in O(n^2), the
   sum over blocks of frequencies: ``hapticlib.model.chain_modes``). The dense route it replaces
   (the eigendecomposition of the 512 x 512 state matrix, an SVD, 2n x points temporaries) is
   timed once beside it, with the two routes' largest difference relative to each response's
   largest value.

Times are the best of several repeats. Exit status 0 if every target is met, 1 otherwise.
"""

from __future__ import annotations

import subprocess
import sys
import time
import timeit
from pathlib import Path

import control
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from helpers import state_space  # noqa: E402  (the tests' independent python-control model)

import hapticlib.model.discretize as discretize  # noqa: E402
from hapticlib.model.device import Device, hbfd  # noqa: E402
from hapticlib.model.kinds import discrete_twoport  # noqa: E402
from hapticlib.model.zdomain import backward_difference, frequency_grid  # noqa: E402

N = 10_000
TARGET_CONTROL = 150.0
TARGET_CHAIN = 12.0
TARGET_STARTUP = 1.0
TARGET_DESIGN = 10.0
TARGET_SAMPLED = 4.0
N_LONG = 256


def best_s(fn, repeat=7):
    timer = timeit.Timer(fn)
    number, _ = timer.autorange()
    return min(timer.repeat(repeat=repeat, number=number)) / number


def in_turn_s(fns, repeat=7):
    """The best time of each function, the functions timed in turn (each round times each once),
    so that a change of the machine's speed meets them alike."""
    timers = [timeit.Timer(fn) for fn in fns]
    numbers = [t.autorange()[0] for t in timers]
    best = [float("inf")] * len(fns)
    for _ in range(repeat):
        for i, (t, k) in enumerate(zip(timers, numbers, strict=True)):
            best[i] = min(best[i], t.timeit(number=k) / k)
    return best


def dense_sampled(device, w):
    """The sampled model through the dense eigendecomposition, whatever the chain's length."""
    saved = discretize.MODES_MIN_MASSES
    discretize.MODES_MIN_MASSES = 10**9
    try:
        return discrete_twoport(device, w, model="sampled")
    finally:
        discretize.MODES_MIN_MASSES = saved


def control_route(device, w):
    """``(Y, Fm)`` of eq. (2) through python-control, frequency first."""
    T = device.sample_time
    vel = control.c2d(state_space(device, ["v_h", "-v_d", "F_meas"]), T, "tustin")
    pos = control.c2d(state_space(device, ["x_h", "-x_d"]), T, "tustin")  # Y(s)/s
    # F_meas/s
    force = control.c2d(state_space(device, ["F_meas"]) * control.tf([1], [1, 0]), T, "tustin")
    Hv = np.moveaxis(vel.frequency_response(w).complex, -1, 0)
    Hx = np.moveaxis(pos.frequency_response(w).complex, -1, 0)
    Hf = np.moveaxis(force.frequency_response(w).complex, -1, 0)
    bd = backward_difference(w, T)
    Y = np.empty((len(w), 2, 2), dtype=complex)
    Y[:, :, 0] = Hv[:, :2, 0]
    Y[:, :, 1] = Hx[:, :, 1] * bd[:, None]
    Fm = np.stack([Hv[:, 2, 0], Hf[:, 0, 1] * bd], axis=-1)
    return Y, Fm


def chain(n: int) -> Device:
    """A chain of ``n`` equal masses with the HBFD's total mass, 10 % damping ratio."""
    return Device.from_damping_ratio(
        [5.0 / n] * n, [1e5 * n] * (n - 1), 0.1, 5.0, 1e-3, name=f"{n} masses"
    )


def process_s(cmd, repeat=7) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> int:
    d = hbfd()
    w = frequency_grid(d.sample_time, 1.0, N)
    Y, Fm = discrete_twoport(d, w)
    Yc, Fmc = control_route(d, w)
    err = max(
        np.max(np.abs(Y - Yc) / np.abs(Yc).max()),
        np.max(np.abs(Fm - Fmc) / np.abs(Fmc).max()),
    )
    t_ours = best_s(lambda: discrete_twoport(d, w))
    t_ctrl = best_s(lambda: control_route(d, w), repeat=3)
    r1 = t_ctrl / t_ours

    c4, c64 = chain(4), chain(64)
    t4 = best_s(lambda: discrete_twoport(c4, w))
    t64 = best_s(lambda: discrete_twoport(c64, w))
    r2 = t64 / t4

    long = chain(N_LONG)
    t_long_eq2, t_long_sampled = in_turn_s(
        [lambda: discrete_twoport(long, w), lambda: discrete_twoport(long, w, model="sampled")]
    )
    r5 = t_long_sampled / t_long_eq2
    t0 = time.perf_counter()
    Yd, Fmd = dense_sampled(long, w)
    t_dense = time.perf_counter() - t0
    Ys, Fms = discrete_twoport(long, w, model="sampled")
    agree = max(
        np.max(np.abs(Ys[:, :, 1] - Yd[:, :, 1]) / np.abs(Yd[:, :, 1]).max(axis=0)),
        np.max(np.abs(Fms[:, 1] - Fmd[:, 1])) / np.abs(Fmd[:, 1]).max(),
    )

    py = sys.executable
    t_base = process_s([py, "-c", "import numpy, scipy.linalg"])
    t_numpy, t_start, pairs = [], [], []
    for _ in range(7):  # in turn, so that the ratio is taken while the machine's speed holds
        t_numpy.append(process_s([py, "-c", "import numpy"], repeat=1))
        t_start.append(process_s([py, "-m", "hapticlib", "--version"], repeat=1))
        pairs.append(t_start[-1] / t_numpy[-1])
    t_numpy, t_start, r3 = min(t_numpy), min(t_start), sorted(pairs)[len(pairs) // 2]
    t_design = process_s(
        [
            py,
            "-m",
            "hapticlib",
            "design",
            "impedance",
            "data/devices/hbfd.toml",
            "--bc",
            "100",
        ],
        repeat=3,
    )
    r4 = t_design / t_base

    ok = [
        r1 >= TARGET_CONTROL and err < 1e-9,
        r2 <= TARGET_CHAIN,
        r3 <= TARGET_STARTUP,
        r4 <= TARGET_DESIGN,
        r5 <= TARGET_SAMPLED,
    ]
    print(f"python-control {control.__version__}, numpy {np.__version__}; {N} grid points")
    print(
        f"1. HBFD responses (Y and F_meas): hapticlib {t_ours * 1e3:.2f} ms, python-control "
        f"{t_ctrl * 1e3:.1f} ms: {r1:.0f}x (target >= {TARGET_CONTROL:g}x), agree to {err:.1e} "
        f"relative: {'yes' if ok[0] else 'NO'}"
    )
    print(
        f"2. 64-mass chain {t64 * 1e3:.1f} ms, 4-mass chain {t4 * 1e3:.2f} ms: {r2:.1f}x "
        f"(target <= {TARGET_CHAIN:g}x): {'yes' if ok[1] else 'NO'}"
    )
    print(
        f"3. 'hapticlib --version' process {t_start * 1e3:.0f} ms, 'import numpy' "
        f"{t_numpy * 1e3:.0f} ms: {r3:.2f}x, the median of 7 pairs (target <= "
        f"{TARGET_STARTUP:g}x): {'yes' if ok[2] else 'NO'}"
    )
    print(
        f"4. 'design impedance' process (exact loop) {t_design * 1e3:.0f} ms: {r4:.1f}x 'import "
        f"numpy, scipy.linalg' ({t_base * 1e3:.0f} ms; target <= {TARGET_DESIGN:g}x): "
        f"{'yes' if ok[3] else 'NO'}"
    )
    print(
        f"5. {N_LONG}-mass chain, sampled model {t_long_sampled * 1e3:.0f} ms, eq. (2) "
        f"{t_long_eq2 * 1e3:.0f} ms: {r5:.1f}x (target <= {TARGET_SAMPLED:g}x): "
        f"{'yes' if ok[4] else 'NO'}; the dense route {t_dense:.2f} s (once), the routes agree "
        f"to {agree:.1e} of each response's largest value"
    )
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
