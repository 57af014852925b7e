"""Regenerating the experiment logs in ``data/``: provenance sidecars and the manifest.

``python -m hapticlib experiments regenerate`` computes every log of
:data:`hapticlib.report.experiments.EXPERIMENTS`, writes it as CSV (:mod:`hapticlib.io.logs`)
with a JSON sidecar that says what produced it, and rewrites ``data/MANIFEST.json`` (every
file under ``data/`` with its sha256 and producer); ``--check`` recomputes them and compares the
bytes with the stored files.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__, _checks
from ..io.logs import atomic_write, csv_bytes, json_bytes, sha256
from ..sim.simulator import Setup
from .experiments import COULOMB, EXPERIMENTS, SEED, TRUE_GROUND_DAMPING, design_device

__all__ = ["Built", "build", "manifest", "regenerate", "describe_setup", "HAND_WRITTEN"]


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
    """One log as bytes: the CSV and its JSON sidecar."""

    csv_name: str
    csv: bytes
    sidecar: bytes


def build(names=None, *, progress: bool | None = None):
    """Compute the logs of the named experiments (all by default); returns a list of Built."""
    names = list(EXPERIMENTS) if names is None else list(names)
    for n in names:
        _checks.choice("experiment", n, tuple(EXPERIMENTS))
    if progress is None:
        progress = sys.stderr.isatty()
    it = names
    if progress:
        from tqdm import tqdm

        it = tqdm(names, desc="experiments", unit="experiment")
    built = []
    for n in it:
        for fname, log in EXPERIMENTS[n]().items():
            data = csv_bytes(log.columns, log.rows)
            side = {
                "file": fname,
                "sha256": sha256(data),
                "experiment": n,
                "description": log.description,
                "columns": list(log.columns),
                "rows": int(np.asarray(log.rows).shape[0]),
                "produced_by": f"python -m hapticlib experiments regenerate (hapticlib {__version__}, experiment '{n}')",
                "hapticlib_version": __version__,
                "seed": SEED,
                "setup": describe_setup(log.setup) if log.setup is not None else None,
                "design_model": describe_setup(design_device()),
                "stand_in": {"ground_damping_Nspm": TRUE_GROUND_DAMPING, "coulomb_N": COULOMB,
                             "why": "the differences the paper names (section VI); fixed before any result, not tuned"},
            }
            side.update(_jsonable(log.extra))
            built.append(Built(fname, data, json_bytes(side)))
    return built


HAND_WRITTEN = {
    "devices": "written by hand: the paper's HBFD (section V), an input of the book",
    "scenarios": "written by hand: example scenarios for python -m hapticlib simulate",
}


def manifest(built, data_dir) -> bytes:
    """``MANIFEST.json`` bytes listing every file under ``data/`` with its sha256 and producer.

    The experiment logs come from ``built``; the hand-written inputs (device files, example
    scenarios and their README) are read from ``data_dir``.
    """
    files = []
    for b in built:
        for name, data in ((b.csv_name, b.csv), (b.csv_name[:-4] + ".json", b.sidecar)):
            files.append({"path": f"experiments/{name}", "sha256": sha256(data), "bytes": len(data),
                          "produced_by": "python -m hapticlib experiments regenerate"})
    data_dir = Path(data_dir)
    for folder, producer in HAND_WRITTEN.items():
        for p in sorted((data_dir / folder).glob("*")) if (data_dir / folder).is_dir() else []:
            if p.is_file():
                data = p.read_bytes()
                files.append({"path": f"{folder}/{p.name}", "sha256": sha256(data), "bytes": len(data), "produced_by": producer})
    readme = data_dir / "README.md"
    if readme.is_file():
        data = readme.read_bytes()
        files.append({"path": "README.md", "sha256": sha256(data), "bytes": len(data), "produced_by": "written by hand"})
    return json_bytes({"description": "Every file under data/: inputs written by hand and the simulated stand-in logs "
                       "of the paper's section VI experiments (hapticlib/report/experiments.py, book/experiments.ipynb)",
                       "files": sorted(files, key=lambda f: f["path"])})


def regenerate(data_dir, *, check: bool = False, names=None, progress: bool | None = None):
    """Write (or, with ``check``, compare) every log under ``data_dir/experiments``.

    Returns the list of relative paths that differ from the stored files (``check``: also the
    stale logs that no experiment produces any more) or that were written (the stale ones are
    removed). With ``names``, only those experiments are computed and the manifest is left
    alone.
    """
    data_dir = Path(data_dir)
    built = build(names, progress=progress)
    outputs = {}
    for b in built:
        outputs[f"experiments/{b.csv_name}"] = b.csv
        outputs[f"experiments/{b.csv_name[:-4]}.json"] = b.sidecar
    if names is None:
        outputs["MANIFEST.json"] = manifest(built, data_dir)
    differ = []
    for rel, data in outputs.items():
        path = data_dir / rel
        if check:
            if not path.exists() or path.read_bytes() != data:
                differ.append(rel)
        else:
            atomic_write(path, data)
            differ.append(rel)
    if names is None:  # a log that no experiment produces any more is stale
        stale = sorted(f"experiments/{p.name}" for p in (data_dir / "experiments").glob("*")
                       if p.is_file() and f"experiments/{p.name}" not in outputs)
        if check:
            differ += stale
        else:
            for rel in stale:
                (data_dir / rel).unlink()
    return differ
