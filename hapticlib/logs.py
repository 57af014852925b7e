"""Experiment logs in ``data/``: CSV tables with JSON sidecars and a manifest of checksums.

Every log is a CSV file (one row per sample or per trial; column names carry SI units) with a
sidecar ``NAME.json`` that says what produced it: the experiment, every parameter of the
simulated device and of the design model, the human model, the seed, the hapticlib version
and the CSV's sha256. ``data/MANIFEST.json`` lists every file under ``data/`` with its sha256
and its producer. Numbers are written with a fixed format (``%.6e``, seven significant
digits), so the same computation gives the same bytes.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["FLOAT_FORMAT", "write_csv", "read_csv", "sha256", "write_json", "csv_bytes", "atomic_write"]

FLOAT_FORMAT = "%.6e"


def sha256(data: bytes) -> str:
    """Hex sha256 of ``data``."""
    return hashlib.sha256(data).hexdigest()


def csv_bytes(columns, rows) -> bytes:
    """CSV text of a 2-D float array ``rows`` with header ``columns`` (fixed format, ``\\n``)."""
    rows = np.asarray(rows, dtype=float)
    if rows.ndim != 2 or rows.shape[1] != len(columns):
        raise ValueError(f"rows must have shape (n, {len(columns)}), got {rows.shape}")
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    np.savetxt(buf, rows, fmt=FLOAT_FORMAT, delimiter=",")
    return buf.getvalue().encode("ascii")


def atomic_write(path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename, so
    that a failure never leaves a half-written file behind."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_csv(path, columns, rows) -> str:
    """Write a CSV atomically; returns its sha256."""
    data = csv_bytes(columns, rows)
    atomic_write(path, data)
    return sha256(data)


def json_bytes(obj) -> bytes:
    """Deterministic JSON: sorted keys, two-space indent, trailing newline."""
    return (json.dumps(obj, indent=2, sort_keys=True, allow_nan=False) + "\n").encode("utf-8")


def write_json(path, obj) -> str:
    """Write deterministic JSON atomically; returns its sha256."""
    data = json_bytes(obj)
    atomic_write(path, data)
    return sha256(data)


def read_csv(path):
    """Read a log: ``(columns, array)``."""
    path = Path(path)
    with open(path, encoding="ascii") as f:
        header = f.readline().strip().split(",")
    rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, rows
