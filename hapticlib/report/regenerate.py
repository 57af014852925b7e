"""Regenerating the experiment logs in ``data/``: provenance sidecars and the manifest.

``python -m hapticlib experiments regenerate`` computes every log of
:data:`hapticlib.report.experiments.EXPERIMENTS`, writes it as CSV (:mod:`hapticlib.io.logs`)
with a JSON sidecar that says what produced it, and rewrites ``data/MANIFEST.json`` (every
file under ``data/`` with its sha256 and producer); ``--check`` recomputes them and compares them
with the stored files under each log's reproducibility contract (:mod:`hapticlib.report.log`):
byte for byte, or, where the bytes differ, every column identical but the ones the log declares
noise-amplifying, which must agree within their tolerance. It says which of the two held.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__, _checks
from ..io.logs import atomic_write_all, csv_bytes, json_bytes, sha256
from ..sim.simulator import Setup
from .experiments import EXPERIMENTS
from .log import compare_csv
from .standin import COULOMB, EXPLANATION, PAPER_LATENCY, SEED, TRUE_GROUND_DAMPING, design_device

__all__ = [
    "Built",
    "build",
    "manifest",
    "regenerate",
    "outcome",
    "outcome_summary",
    "describe_setup",
    "HAND_WRITTEN",
    "ALONE",
    "IDENTICAL",
    "WITHIN",
]


def _jsonable(x):
    if dataclasses.is_dataclass(x):
        d = {"type": type(x).__name__}
        d.update({f.name: _jsonable(getattr(x, f.name)) for f in dataclasses.fields(x)})
        return d
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def describe_setup(setup: Setup) -> dict:
    """Every parameter of a simulation set-up, as plain JSON types."""
    return _jsonable(setup)


@dataclass(frozen=True)
class Built:
    """One log as bytes: the CSV and its JSON sidecar, and the log's cross-platform tolerance."""

    csv_name: str
    csv: bytes
    sidecar: bytes
    tolerance: dict = dataclasses.field(default_factory=dict)


#: The experiments that run in a process of their own: the exact loop's searches, whose end point
#: on a flat worst case follows the last bits of BLAS, and those depend on what the process
#: computed before (BLAS kernels take other paths for differently aligned arrays).
ALONE = ("exact", "guarantee_search", "velocity")


def build(names=None, *, progress: bool | None = None, jobs: int | None = None):
    """Compute the logs of the named experiments (all by default); returns a list of Built.

    Two kinds of fresh process, ``jobs`` at once (default: one per core): each experiment of
    :data:`ALONE` in one of its own, so that no other computation precedes it; the simulated
    experiments together in another, in the order of ``names``, sharing its cache of sweeps
    (their bytes do not depend on what ran before them). So the bytes of a log are the same
    whether it is regenerated alone (``--only``) or with all the others, for any ``jobs``; the
    logs come back in the order of ``names``. ``jobs=0`` computes everything in this process
    instead (a quick check of the simulated logs; a search's end point may then move within its
    log's tolerance).

    Interrupted (Ctrl-C, SIGTERM under :func:`hapticlib.io.logs.terminating_signals`, or an
    experiment that fails), it ends its workers at once rather than wait for them; a worker
    whose parent is gone (kill -9) ends by itself within :data:`WATCH_PERIOD`.
    """
    import concurrent.futures as cf
    import multiprocessing

    names = list(EXPERIMENTS) if names is None else list(names)
    for n in names:
        _checks.choice("experiment", n, tuple(EXPERIMENTS))
    groups = [[n] for n in names if n in ALONE]
    rest = [n for n in names if n not in ALONE]
    groups += [rest] if rest else []
    if jobs is None:
        jobs = min(os.cpu_count() or 1, len(groups))
    jobs = _checks.integer("jobs", jobs, "a number of processes, 0 to 64", low=0, high=64)
    if progress is None:
        progress = sys.stderr.isatty()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(names), desc="experiments", unit="experiment")
    done = {}
    try:
        if jobs == 0:
            done.update(_build_group(names, bar))
        else:
            # spawn: a fresh interpreter, never a fork of a process whose numba threads may run;
            # one group per process
            ctx = multiprocessing.get_context("spawn")
            pool = cf.ProcessPoolExecutor(
                jobs,
                mp_context=ctx,
                max_tasks_per_child=1,
                initializer=_watch_parent,
                initargs=(os.getpid(),),
            )
            try:
                futures = {pool.submit(_build_group, g): g for g in groups}
                for f in cf.as_completed(futures):
                    done.update(f.result())
                    if bar is not None:
                        bar.update(len(futures[f]))
            except BaseException:
                _stop(pool)  # Ctrl-C, SIGTERM or a failed experiment: the workers end now
                raise
            pool.shutdown(wait=True)
    finally:
        if bar is not None:
            bar.close()
    return [b for n in names for b in done[n]]


#: How often a worker looks whether the process that started it is still there (s).
WATCH_PERIOD = 0.25


def _watch_parent(parent: int) -> None:
    """A worker's initializer: end the worker as soon as ``parent`` (the process that asked for
    the logs) is gone, whatever ended it (kill -9 included), instead of computing on as an
    orphan. A daemon thread compares the worker's parent with it every :data:`WATCH_PERIOD`."""
    import threading
    import time

    def watch():
        while os.getppid() == parent:
            time.sleep(WATCH_PERIOD)
        os._exit(3)

    threading.Thread(target=watch, name="watch-parent", daemon=True).start()


def _stop(pool) -> None:
    """End a pool's workers at once (SIGTERM to each, then SIGKILL to any still there after a
    second) and its queues without waiting for the experiments they compute."""
    import time

    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.terminate()
    deadline = time.monotonic() + 1.0
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(0.5)


def _build_group(names, bar=None) -> dict:
    """``{name: [Built, ...]}`` of experiments computed one after the other in this process."""
    out = {}
    for n in names:
        out[n] = _build_one(n)
        if bar is not None:
            bar.update()
    return out


def _build_one(n: str) -> list:
    """The logs of experiment ``n`` as :class:`Built`."""
    built = []
    for fname, log in EXPERIMENTS[n]().items():
        data = csv_bytes(log.columns, log.rows)
        side = {
            "file": fname,
            "sha256": sha256(data),
            "experiment": n,
            "description": log.description,
            "columns": list(log.columns),
            "rows": int(np.asarray(log.rows).shape[0]),
            "produced_by": "python -m hapticlib experiments regenerate (hapticlib "
            f"{__version__}, experiment '{n}')",
            "hapticlib_version": __version__,
            "seed": SEED,
            "setup": describe_setup(log.setup) if log.setup is not None else None,
            "design_model": describe_setup(design_device()),
            "stand_in": {
                "ground_damping_Nspm": TRUE_GROUND_DAMPING,
                "coulomb_N": COULOMB,
                "latency": PAPER_LATENCY.as_dict(),
                "why": "the differences the paper names (section VI): the damping, the friction, "
                "the sensors and the latency where section VI puts it, fixed before any result",
                "illustrative_latency": EXPLANATION.as_dict(),
                "illustrative_latency_why": "chosen after the hypothesis tables were seen: a "
                "value inside the band of actuator latencies consistent with the paper's k_c2 "
                "(hypothesis_bands.csv), used for the traces, maps and explorations; not a fit "
                "of its own, and other causes (an electrical lag) fit as well",
            },
            "reproducibility": log.contract(),
        }
        side.update(_jsonable(log.extra))
        built.append(Built(fname, data, json_bytes(side), dict(log.tolerance)))
    return built


HAND_WRITTEN = {
    "devices": "written by hand: the paper's HBFD (section V), an input of the book",
    "scenarios": "written by hand: example scenarios for python -m hapticlib simulate",
}


def manifest(built, data_dir, extra=()) -> bytes:
    """``MANIFEST.json`` bytes listing every file under ``data/`` with its sha256 and producer.

    The experiment logs come from ``built`` (and ``extra``: ``(name, bytes)`` of stored logs kept
    as they are); the hand-written inputs (device files, example scenarios and their README) are
    read from ``data_dir``.
    """
    files = []
    logs = [
        (name, data)
        for b in built
        for name, data in ((b.csv_name, b.csv), (b.csv_name[:-4] + ".json", b.sidecar))
    ]
    for name, data in logs + list(extra):
        files.append(
            {
                "path": f"experiments/{name}",
                "sha256": sha256(data),
                "bytes": len(data),
                "produced_by": "python -m hapticlib experiments regenerate",
            }
        )
    data_dir = Path(data_dir)
    for folder, producer in HAND_WRITTEN.items():
        for p in sorted((data_dir / folder).glob("*")) if (data_dir / folder).is_dir() else []:
            if p.is_file():
                data = p.read_bytes()
                files.append(
                    {
                        "path": f"{folder}/{p.name}",
                        "sha256": sha256(data),
                        "bytes": len(data),
                        "produced_by": producer,
                    }
                )
    readme = data_dir / "README.md"
    if readme.is_file():
        data = readme.read_bytes()
        files.append(
            {
                "path": "README.md",
                "sha256": sha256(data),
                "bytes": len(data),
                "produced_by": "written by hand",
            }
        )
    return json_bytes(
        {
            "description": "Every file under data/: inputs written by hand and the simulated "
            "stand-in logs of the paper's section VI experiments "
            "(hapticlib/report/experiments.py, book/experiments.ipynb)",
            "files": sorted(files, key=lambda f: f["path"]),
        }
    )


#: How a stored file compared with a fresh computation (:func:`regenerate` with ``check``).
IDENTICAL, WITHIN = "identical", "within tolerance"


def _without(obj: dict, *keys) -> dict:
    return {k: v for k, v in obj.items() if k not in keys}


def _compare(rel: str, stored: bytes, fresh: bytes, tolerance: dict, within: set) -> str:
    """:data:`IDENTICAL`, :data:`WITHIN` (the log's contract holds, its bytes differ) or what
    differs."""
    if stored == fresh:
        return IDENTICAL
    if rel.endswith(".csv"):
        if not tolerance:
            return "differs (its contract: identical on every platform)"
        why = compare_csv(stored, fresh, tolerance)
        return WITHIN if why is None else f"differs: {why}"
    try:
        a, b = json.loads(stored), json.loads(fresh)
    except ValueError:
        return "differs (not JSON)"
    if rel == "MANIFEST.json":

        def entries(m):
            return [
                _without(f, "sha256", "bytes") if f.get("path") in within else f
                for f in m.get("files", [])
            ]

        same = _without(a, "files") == _without(b, "files") and entries(a) == entries(b)
    else:  # a sidecar: the same provenance, its CSV's checksum aside where the CSV is within
        # tolerance
        same = f"experiments/{a.get('file')}" in within and _without(a, "sha256") == _without(
            b, "sha256"
        )
    return WITHIN if same else "differs"


def _ours(data_dir: Path) -> set:
    """The logs the stored manifest says ``regenerate`` wrote: the only ones it may remove."""
    from ..io.files import read_text_file

    try:
        m = json.loads(read_text_file(data_dir / "MANIFEST.json", "manifest", 10_000_000))
    except (ValueError, OSError):
        return set()
    return {
        f.get("path")
        for f in m.get("files", [])
        if isinstance(f, dict)
        and str(f.get("produced_by", "")).startswith("python -m hapticlib experiments regenerate")
    }


def _stored(path: Path) -> bytes | None:
    """A stored file's bytes (``None`` if missing), read as a regular file only."""
    from ..io.files import read_regular_file

    if not path.exists():
        return None
    return read_regular_file(path, "stored log", 200_000_000)


def regenerate(
    data_dir, *, check: bool = False, names=None, progress: bool | None = None, jobs=None
):
    """Write (or, with ``check``, compare) every log under ``data_dir/experiments``.

    Without ``check``: every file is written to a temporary file first, then all are moved into
    place at once with the terminating signals held back, so an interruption leaves the old set
    or the new one, never a mix. A log that no experiment produces any more is removed only if
    the stored manifest says ``regenerate`` wrote it; any other file is kept (and reported).
    The manifest always lists what is on disk afterwards (with ``names``, the other experiments'
    stored logs as they are). Returns ``{"written": [...], "removed": [...], "kept": [...]}``.

    With ``check``: returns ``{path: outcome}`` for every file, the outcome :data:`IDENTICAL`,
    :data:`WITHIN` (the bytes differ, the log's cross-platform contract holds) or a sentence that
    says what differs (a stale log of ours: ``"stale"``; a file nobody wrote is not judged).
    ``jobs``: as :func:`build`.
    """
    data_dir = Path(data_dir)
    built = build(names, progress=progress, jobs=jobs)
    outputs, tolerance = {}, {}
    for b in built:
        outputs[f"experiments/{b.csv_name}"] = b.csv
        outputs[f"experiments/{b.csv_name[:-4]}.json"] = b.sidecar
        tolerance[f"experiments/{b.csv_name}"] = b.tolerance
    ours = _ours(data_dir)
    present = (
        {
            f"experiments/{p.name}"
            for p in sorted((data_dir / "experiments").glob("*"))
            if p.is_file()
        }
        if (data_dir / "experiments").is_dir()
        else set()
    )
    stale = sorted(r for r in present - outputs.keys() if r in ours) if names is None else []
    kept = sorted(r for r in present - outputs.keys() if r not in ours)
    if names is None:
        outputs["MANIFEST.json"] = manifest(built, data_dir)
    else:  # the manifest of what will be on disk: these experiments fresh, the others as stored
        outputs["MANIFEST.json"] = _partial_manifest(built, data_dir, ours)
    if check:
        result, within = {}, set()
        order = sorted(outputs, key=lambda r: (r == "MANIFEST.json", not r.endswith(".csv"), r))
        for rel in order:
            stored = _stored(data_dir / rel)
            if stored is None:
                result[rel] = "missing"
                continue
            outcome = _compare(rel, stored, outputs[rel], tolerance.get(rel, {}), within)
            if outcome == WITHIN:  # a log, or the sidecar of one: the manifest may differ there
                within.add(rel)
            result[rel] = outcome
        for rel in stale:
            result[rel] = "stale"
        return result
    (data_dir / "experiments").mkdir(parents=True, exist_ok=True)
    atomic_write_all(
        {data_dir / rel: data for rel, data in outputs.items()},
        remove=[data_dir / rel for rel in stale],
    )
    return {"written": sorted(outputs), "removed": stale, "kept": kept}


def _partial_manifest(built, data_dir: Path, ours: set) -> bytes:
    """The manifest after regenerating some experiments: theirs fresh, the other stored logs of
    ours as they are on disk."""
    fresh = {b.csv_name for b in built} | {b.csv_name[:-4] + ".json" for b in built}
    kept = []
    for rel in sorted(ours):
        name = rel.split("/", 1)[1]
        path = data_dir / rel
        if name not in fresh and path.is_file():
            kept.append((name, _stored(path)))
    return manifest(built, data_dir, extra=kept)


def outcome(files: dict, check: bool) -> dict:
    """:func:`regenerate`'s answer as JSON (``experiments regenerate --json``): what was
    written, or, with ``check``, each file by its outcome (``identical``, ``within_tolerance``,
    ``differ``: the file and what differs)."""
    if not check:
        return {"check": False, **files}
    return {
        "check": True,
        "identical": [f for f, o in files.items() if o == IDENTICAL],
        "within_tolerance": [f for f, o in files.items() if o == WITHIN],
        "differ": {f: o for f, o in files.items() if o not in (IDENTICAL, WITHIN)},
    }


def outcome_summary(out: dict, data) -> str:
    """:func:`outcome` (under the folder ``data``) as text: what was written, or what a check
    found."""
    if not out["check"]:
        text = (
            f"wrote {len(out['written'])} files under {data} (all at once: an interruption "
            "keeps the old set)"
        )
        if out["removed"]:
            text += (
                f"; removed {len(out['removed'])} stale logs of an earlier version: "
                + ", ".join(out["removed"])
            )
        if out["kept"]:
            text += (
                f"; kept {len(out['kept'])} files that no experiment writes (not ours, not "
                "touched): " + ", ".join(out["kept"])
            )
        return text
    if out["differ"]:
        return "these files differ from a fresh computation: " + "; ".join(
            f"{f} ({o})" for f, o in out["differ"].items()
        )
    same, close = out["identical"], out["within_tolerance"]
    return (
        f"all {len(same) + len(close)} files match a fresh computation: {len(same)} byte for byte"
        + (
            f", {len(close)} within the cross-platform tolerance of their logs (data/README.md): "
            + ", ".join(close)
            if close
            else ""
        )
    )
