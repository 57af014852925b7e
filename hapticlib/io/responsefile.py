"""Measured two-port responses as CSV files: the format, reading and writing.

A response file is a CSV with one row per frequency and the header ::

    w_rad_per_s,Y11_re,Y11_im,Y12_re,Y12_im,Y21_re,Y21_im,Y22_re,Y22_im

optionally followed by ``,Fm1_re,Fm1_im,Fm2_re,Fm2_im`` (``F_meas`` per ``F_h`` and per ``F_d``,
which the admittance display needs). ``Y`` is in the paper's sign convention, ``[v_h, -v_d]``
per ``[F_h, F_d]``, in SI units (m/(N·s)); the frequencies are strictly increasing in
``(0, pi/T)``. A device file points to it (:mod:`hapticlib.io.devicefile`)::

    name = "my device, measured 2026-11"
    sample_time = 0.001
    response = "my_device_response.csv"   # relative to the device file
    accuracy = 1e-5                       # optional: relative error bound of every entry

Every problem -- a missing or unreadable file, a wrong header, a row of the wrong length, a
value that is not a finite number, frequencies out of order or beyond Nyquist -- is a
``ValueError`` whose message names the file, the row (counting the header as row 1) and the
column.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..errors import InputError
from ..units import number
from .files import read_text_file

__all__ = [
    "COLUMNS",
    "FM_COLUMNS",
    "MAX_RESPONSE_BYTES",
    "response_csv_bytes",
    "read_response",
    "write_response",
    "WrittenResponse",
]

COLUMNS = [
    "w_rad_per_s",
    "Y11_re",
    "Y11_im",
    "Y12_re",
    "Y12_im",
    "Y21_re",
    "Y21_im",
    "Y22_re",
    "Y22_im",
]
FM_COLUMNS = ["Fm1_re", "Fm1_im", "Fm2_re", "Fm2_im"]
#: Largest response file read, bytes (a million rows or so).
MAX_RESPONSE_BYTES = 200_000_000


def response_csv_bytes(w, Y, Fm=None) -> bytes:
    """The CSV of a response (17 significant digits: it reads back bit for bit)."""
    w = _checks.frequencies("w", w)
    Y = _checks.array("Y", Y, shape=(2, 2), dtype=complex)
    if Y.shape != (w.size, 2, 2):
        raise InputError(
            f"Y must have shape ({w.size}, 2, 2), one two-port a frequency, got {Y.shape}"
        )
    if Fm is not None:
        Fm = _checks.array("Fm", Fm, shape=(2,), dtype=complex)
        if Fm.shape != (w.size, 2):
            raise InputError(f"Fm must have shape ({w.size}, 2), got {Fm.shape}")
    cols = [w] + [
        part(Y[:, i, j]) for i in range(2) for j in range(2) for part in (np.real, np.imag)
    ]
    header = list(COLUMNS)
    if Fm is not None:
        Fm = np.asarray(Fm, dtype=complex)
        cols += [part(Fm[:, j]) for j in range(2) for part in (np.real, np.imag)]
        header += FM_COLUMNS
    buf = io.StringIO()
    buf.write(",".join(header) + "\n")
    np.savetxt(buf, np.column_stack(cols) + 0.0, fmt="%.17g", delimiter=",")
    return buf.getvalue().encode("ascii")


@dataclass(frozen=True)
class WrittenResponse:
    """What :func:`write_response` wrote: the device's discrete two-port (``model``; ``"measured"``
    for a measured response) at ``n`` frequencies from ``w_first`` to ``w_last`` rad/s (the grid
    from ``wmin`` to Nyquist) in the file ``out``, with the ``F_meas`` columns if
    ``measured_force``."""

    device: str
    model: str
    wmin: float
    n: int
    out: str
    measured_force: bool
    w_first: float
    w_last: float

    def to_dict(self) -> dict:  # the JSON the command line prints (hapticlib.io.json_fields)
        return {
            "device": self.device,
            "model": self.model,
            "wmin": self.wmin,
            "n": self.n,
            "out": self.out,
            "measured_force": self.measured_force,
        }

    def summary(self) -> str:
        return (
            f"{self.device}: discrete two-port ({self.model}) at {self.n} frequencies from "
            f"{self.w_first:.6g} to {self.w_last:.6g} rad/s written to "
            f"{self.out}" + ("" if self.measured_force else " (no load cell: no F_meas columns)")
        )


def write_response(
    device, out, *, model: str = "sampled", wmin: float = 1.0, n: int = 10_000, source=None
) -> WrittenResponse:
    """Write ``device``'s two-port (``model``; a measured device's own response, whatever
    ``model``) on its grid from ``wmin`` (``n`` points) to the response file ``out``
    (:func:`response_csv_bytes`, written at once: :func:`~hapticlib.io.logs.atomic_write`).
    A response that is not finite on the grid is an :class:`~hapticlib.errors.InputError` naming
    ``source`` (the device file; the device's name if not given), and nothing is written."""
    from .logs import atomic_write

    measured = device.kind == "measured"
    w = device.grid(wmin, n)
    has_f = device.has_measured_force
    Y, Fm = device.twoport(w, measured_force=has_f, model="eq2" if measured else model)
    if not (np.all(np.isfinite(Y)) and (Fm is None or np.all(np.isfinite(Fm)))):
        shown = device.name if source is None else source
        raise InputError(f"{shown}: the response is not finite on this grid")
    atomic_write(out, response_csv_bytes(w, Y, Fm))
    shown = "measured" if measured else model
    return WrittenResponse(
        device.name, shown, wmin, int(w.size), out, has_f, float(w[0]), float(w[-1])
    )


def read_response(
    path, sample_time: float, name: str, source: str | None = None, accuracy: float | None = None
):
    """A :class:`~hapticlib.model.measured.MeasuredDevice` from a response file."""
    from ..model.measured import MeasuredDevice

    path = _checks.path("the response file", path)
    T = _checks.number("sample_time", sample_time, "s", positive=True)
    shown = _checks.printable(source or path)
    text = read_text_file(path, "response file", MAX_RESPONSE_BYTES)
    lines = text.splitlines()
    if not lines:
        raise InputError(
            f"{shown}: the response file is empty, expected the header {','.join(COLUMNS)}"
        )
    header = [h.strip() for h in lines[0].split(",")]
    if header not in (COLUMNS, COLUMNS + FM_COLUMNS):
        missing = [c for c in COLUMNS if c not in header]
        extra = [c for c in header if c not in COLUMNS + FM_COLUMNS]
        detail = (
            f"missing {', '.join(missing)}"
            if missing
            else f"unknown {', '.join(extra)}"
            if extra
            else "the columns are out of order or the Fm columns incomplete"
        )
        raise InputError(
            f"{shown}: row 1: the header must be {','.join(COLUMNS)} (optionally followed by "
            f",{','.join(FM_COLUMNS)}): {detail}"
        )
    rows = []
    for k, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(header):
            raise InputError(f"{shown}: row {k} has {len(cells)} values, the header {len(header)}")
        vals = []
        for c, cell in zip(header, cells, strict=True):
            try:
                v = float(cell)
            except ValueError:
                raise InputError(
                    f"{shown}: row {k}, column {c}: {cell.strip()!r} is not a number"
                ) from None
            if not np.isfinite(v):
                raise InputError(
                    f"{shown}: row {k}, column {c}: {cell.strip()!r} is not a finite number"
                )
            vals.append(v)
        rows.append(vals)
    if len(rows) < 2:
        raise InputError(f"{shown}: the response has {len(rows)} rows, at least 2 are needed")
    a = np.array(rows)
    w = a[:, 0]
    bad = np.flatnonzero((w <= 0) | (w >= np.pi / T))
    if bad.size:
        k = int(bad[0])
        raise InputError(
            f"{shown}: row {k + 2}, column w_rad_per_s: {float(w[k])!r} is outside (0, "
            f"{number(np.pi / T, 6)}) rad/s (0 to the Nyquist frequency of T = {number(T, 6)} s)"
        )
    steps = np.flatnonzero(np.diff(w) <= 0)
    if steps.size:
        k = int(steps[0]) + 1
        raise InputError(
            f"{shown}: row {k + 2}, column w_rad_per_s: {float(w[k])!r} does not exceed the row "
            f"before ({float(w[k - 1])!r}); the frequencies must be strictly increasing"
        )
    Y = np.empty((w.size, 2, 2), dtype=complex)
    for n, (i, j) in enumerate(((0, 0), (0, 1), (1, 0), (1, 1))):
        Y[:, i, j] = a[:, 1 + 2 * n] + 1j * a[:, 2 + 2 * n]
    Fm = None
    if len(header) > len(COLUMNS):
        Fm = np.column_stack([a[:, 9] + 1j * a[:, 10], a[:, 11] + 1j * a[:, 12]])
    return MeasuredDevice(w, Y, Fm, T, name, shown, accuracy=accuracy)
