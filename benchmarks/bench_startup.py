"""Benchmark: what a user waits for before a command does its work (issue 35, items 3 and 5).

Run on demand from the repository root (not collected by pytest)::

    python benchmarks/bench_startup.py [--runs N]

1. **``--version`` and ``--help``** as whole processes against ``python -c "import numpy"``,
   run in turn (A B A B ...) so that the ratio is taken pair by pair while the machine's speed
   drifts: the median ratio is the figure. Target: at most 1.0x (the command line imports no
   numpy before a verb runs; ``tests/test_startup.py`` checks that without timing anything).
2. **``simulate``** on ``data/scenarios/impedance_penalty_release.toml`` (3 s of simulated
   time) as a whole process, against the same baseline in turn: its wall time and the factor
   by which it is faster than real time. Target: at least 5x faster than real time (wall at
   most 0.2x the simulated duration). Then the same steps inside one fresh process, each timed
   (the median over the runs): the imports (numpy, numba, hapticlib's), the scenario (its
   start check is the first compiled call: numba loads its registries, whose BLAS check
   finds scipy's two BLAS modules preloaded without scipy.linalg's package,
   :mod:`hapticlib.sim.blascheck`, and the check's cached code; whether the process imported
   scipy.linalg is printed, and what importing it would cost is timed apart, in another
   process), the first simulation (the loop's cached code loaded) and a
   second one (the simulation alone), the verdict (its high-pass, :mod:`hapticlib.sim.highpass`,
   scipy's filter without importing scipy.signal: the first call loads its cached loop) and the
   CSV. *Start-up* is everything but the second simulation; what the whole command
   takes beyond these steps (the interpreter's start and shut-down, the parsing, the energy
   summary and the printing) is printed as the difference.

Every figure is a median over ``--runs`` runs (default 7), and the machine's load (the
1-minute load average before and after, and the CPUs this process may use) is printed with
it: figures measured while other work holds the cores are slower, their ratios less so. The
simulation of one trial runs on one core; nothing here depends on both. Exit status 0 if every
target is met, 1 otherwise.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = "data/scenarios/impedance_penalty_release.toml"
DURATION = 3.0  # s, the scenario's
TARGET_VERSION = 1.0
TARGET_REALTIME = 5.0

#: The simulate command's steps, timed inside one fresh process; prints a JSON object of seconds.
PHASES = """
import json, sys, tempfile, time, os
t = [time.perf_counter()]
def mark():
    t.append(time.perf_counter())
import numpy; mark()
import numba; mark()
from hapticlib.io.scenario import load_scenario, write_log_csv, LOGGED
from hapticlib.sim.simulator import simulate
from hapticlib.sim.verdict import stability_verdict
mark()
sc = load_scenario(sys.argv[1]); mark()
result = simulate(sc.setup, sc.gains, progress=False, channels=LOGGED); mark()
result = simulate(sc.setup, sc.gains, progress=False, channels=LOGGED); mark()
stability_verdict(result, after=sc.verdict_after, window=sc.verdict_window); mark()
with tempfile.TemporaryDirectory() as d:
    write_log_csv(result, os.path.join(d, 'log.csv')); mark()
names = ['numpy', 'numba', 'hapticlib', 'scenario', 'first simulation', 'simulation',
         'verdict', 'csv']
out = {n: b - a for n, a, b in zip(names, t, t[1:])}
print(json.dumps([out, 'scipy.linalg' in sys.modules]))
"""


#: scipy.linalg's import after numpy's, seconds: what numba's BLAS check would add to its
#: registries without the preload.
LINALG = (
    "import time, numpy; t = time.perf_counter(); import scipy.linalg; "
    "print(time.perf_counter() - t)"
)


def wall(cmd) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=False, capture_output=True, cwd=ROOT)
    return time.perf_counter() - t0


def paired(cmd_a, cmd_b, runs: int):
    """Medians of A's and B's wall times and of the ratio A/B pair by pair (one warm-up each)."""
    wall(cmd_a), wall(cmd_b)
    a, b = [], []
    for _ in range(runs):
        a.append(wall(cmd_a))
        b.append(wall(cmd_b))
    ratio = statistics.median(x / y for x, y in zip(a, b, strict=True))
    return statistics.median(a), statistics.median(b), ratio


def load() -> str:
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    one = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"1-minute load {one:.2f} on {cpus} CPU(s)"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=7, help="counted runs of each command")
    args = parser.parse_args(argv)
    py = sys.executable
    baseline = [py, "-c", "import numpy"]
    before = load()

    t_ver, t_np, r_ver = paired([py, "-m", "hapticlib", "--version"], baseline, args.runs)
    t_help, t_np2, r_help = paired([py, "-m", "hapticlib", "--help"], baseline, args.runs)
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"bench_startup_{os.getpid()}.csv"
    sim = [py, "-m", "hapticlib", "simulate", SCENARIO, "--out", str(out)]
    try:
        t_sim, t_np3, r_sim = paired(sim, baseline, args.runs)
    finally:
        out.unlink(missing_ok=True)
    phases = []
    for _ in range(args.runs):
        res = subprocess.run(
            [py, "-c", PHASES, SCENARIO], check=True, capture_output=True, text=True, cwd=ROOT
        )
        phases.append(json.loads(res.stdout))
    imported = any(p[1] for p in phases)
    phases = [p[0] for p in phases]
    med = {k: statistics.median(p[k] for p in phases) for k in phases[0]}
    linalg = statistics.median(
        float(
            subprocess.run(
                [py, "-c", LINALG], check=True, capture_output=True, text=True, cwd=ROOT
            ).stdout
        )
        for _ in range(args.runs)
    )
    after = load()

    realtime = DURATION / t_sim
    ok = [r_ver <= TARGET_VERSION, r_help <= TARGET_VERSION, realtime >= TARGET_REALTIME]
    print(f"python {sys.version.split()[0]}; {args.runs} runs each; {before} before, {after} after")
    print(
        f"1. '--version' {t_ver * 1e3:.0f} ms, '--help' {t_help * 1e3:.0f} ms, 'import numpy' "
        f"{statistics.median([t_np, t_np2]) * 1e3:.0f} ms: {r_ver:.2f}x and {r_help:.2f}x "
        f"(target <= {TARGET_VERSION:g}x): {'yes' if ok[0] and ok[1] else 'NO'}"
    )
    print(
        f"2. 'simulate' ({DURATION:g} s simulated) {t_sim * 1e3:.0f} ms wall, {r_sim:.1f}x "
        f"'import numpy' ({t_np3 * 1e3:.0f} ms): {realtime:.2f}x faster than real time "
        f"(target >= {TARGET_REALTIME:g}x): {'yes' if ok[2] else 'NO'}"
    )
    startup = sum(v for k, v in med.items() if k != "simulation")
    print(
        f"   inside one process: start-up {startup * 1e3:.0f} ms, simulation "
        f"{med['simulation'] * 1e3:.1f} ms ({DURATION / med['simulation']:.0f}x real time); "
        "the start-up's steps:"
    )
    for k, v in med.items():
        if k != "simulation":
            print(f"     {k:<17} {v * 1e3:7.1f} ms")
    print(
        f"     (scipy.linalg imported: {'yes' if imported else 'no'}; importing it would take "
        f"{linalg * 1e3:.0f} ms)"
    )
    rest = t_sim - startup - med["simulation"]
    print(
        f"     the command less these steps: {rest * 1e3:+.0f} ms (the interpreter's start and "
        "shut-down, parsing, the energy summary, printing; a difference of medians of separate "
        "runs, so a few tens of ms are noise)"
    )
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())
