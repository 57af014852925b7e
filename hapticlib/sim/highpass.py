"""The verdict's high-pass without :mod:`scipy.signal`: the same bits as ``sosfiltfilt(butter(4,
fc, btype="highpass", fs=1/T, output="sos"), x, axis=-1)`` (issue 35, item 3).

Importing :mod:`scipy.signal` takes about 0.4 s, a third of the ``simulate`` command's wall
time, for one filter design and one filtering. This module is scipy's own code for that one
call (scipy 1.17: ``_filter_design.py``, ``_signaltools.py``, ``_arraytools.py``), cut down to
the branches the call takes -- a 4th-order digital Butterworth high-pass with ``fs`` given, as
second-order sections, run forwards and backwards along the last axis with scipy's default
padding (an odd extension of ``3 * ntaps`` samples) -- each numpy operation the one scipy makes,
in scipy's order, so that the result is bit for bit scipy's (``tests/test_highpass.py`` checks
it with ``np.array_equal``: the stored experiment logs depend on these bits).

- :func:`butter_highpass_sos`: ``butter`` -> ``iirfilter`` -> ``buttap``, ``lp2hp_zpk``,
  ``bilinear_zpk``, ``zpk2sos`` (pairing ``"nearest"``) with ``_cplxreal``,
  ``_nearest_real_complex_idx``, ``_single_zpksos`` and ``zpk2tf`` (``np.poly``'s loop).
- :func:`sosfiltfilt`: ``sosfiltfilt`` with ``_validate_pad``/``odd_ext``, ``sosfilt_zi``/
  ``lfilter_zi`` (with ``scipy.linalg.companion``: :func:`_companion`, so that nothing here
  imports :mod:`scipy.linalg`) and ``sosfilt``, whose compiled per-sample loop (Cython,
  ``_sosfilt``) is :func:`_sosfilt_rows` here, compiled by numba without ``fastmath`` (no
  fused multiply-adds, no reordering: the same roundings as the C loop).

The filtering is in float64, as scipy's for a real signal (the verdict's are float64); a signal
of another real dtype is extended in its own dtype and converted where scipy converts it (in
``sosfilt``), a complex one is refused.
"""

# The code below is adapted from SciPy (scipy/signal/_filter_design.py, _signaltools.py,
# _arraytools.py and the Cython _sosfilt.pyx, version 1.17), which is distributed under the
# BSD 3-Clause License: Copyright (c) 2001-2002 Enthought, Inc. 2003, SciPy Developers. All
# rights reserved. Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the conditions of that license are met (its text is
# scipy's LICENSE.txt, installed with it).

from __future__ import annotations

import numpy as np

__all__ = ["butter_highpass_sos", "sosfiltfilt", "highpass"]

ORDER = 4


# --- the design: butter(4, fc, btype="highpass", fs=fs, output="sos") --------------------------


def _buttap(N: int):
    """``scipy.signal.buttap``: the analog prototype's zeros, poles and gain."""
    z = np.asarray([], dtype=np.float64)
    m = np.arange(-N + 1, N, 2, dtype=np.float64)
    # Middle value is 0 to ensure an exactly real pole
    p = -np.exp(1j * np.pi * m / (2 * N))
    k = 1.0
    return z, p, k


def _relative_degree(z, p) -> int:
    degree = p.shape[0] - z.shape[0]
    if degree < 0:
        raise ValueError("Improper transfer function. Must have at least as many poles as zeros.")
    return degree


def _lp2hp_zpk(z, p, k, wo):
    """``scipy.signal.lp2hp_zpk``."""
    z = np.atleast_1d(np.asarray(z))
    p = np.atleast_1d(np.asarray(p))
    wo = float(wo)
    degree = _relative_degree(z, p)
    z_hp = wo / z
    p_hp = wo / p
    z_hp = np.concatenate((z_hp, np.zeros(degree)))
    k_hp = k * np.real(np.prod(-z) / np.prod(-p))
    return z_hp, p_hp, k_hp


def _bilinear_zpk(z, p, k, fs: float):
    """``scipy.signal.bilinear_zpk``."""
    z = np.atleast_1d(np.asarray(z))
    p = np.atleast_1d(np.asarray(p))
    fs = float(fs)
    degree = _relative_degree(z, p)
    fs2 = 2.0 * fs
    z_z = (fs2 + z) / (fs2 - z)
    p_z = (fs2 + p) / (fs2 - p)
    z_z = np.concatenate((z_z, -np.ones(degree)))
    k_z = k * np.real(np.prod(fs2 - z) / np.prod(fs2 - p))
    return z_z, p_z, k_z


def _poly(seq_of_zeros):
    """``scipy.signal._polyutils.poly`` (``np.poly``'s loop, 1-D)."""
    seq_of_zeros = np.atleast_1d(np.asarray(seq_of_zeros))
    if seq_of_zeros.shape[0] == 0:
        return np.asarray(1.0, dtype=np.real(seq_of_zeros).dtype)
    dt = seq_of_zeros.dtype
    a = np.ones((1,), dtype=dt)
    one = np.ones_like(seq_of_zeros[0])
    for zero in seq_of_zeros:
        a = np.convolve(a, np.stack((one, -zero)), mode="full")
    if np.iscomplexobj(a):
        # if complex roots are all complex conjugates, the roots are real.
        roots = np.asarray(seq_of_zeros, dtype=np.complex128)
        if np.all(np.sort(np.imag(roots)) == np.sort(np.imag(np.conj(roots)))):
            a = np.asarray(np.real(a)).copy()
    return a


def _zpk2tf(z, p, k):
    """``scipy.signal.zpk2tf`` for 1-D zeros."""
    z, p = map(np.asarray, (z, p))
    k = np.asarray(k, dtype=np.result_type(np.real(z), np.real(p), k))
    if np.issubdtype(k.dtype, np.integer):
        k = k.astype(np.float64)
    z = np.atleast_1d(z)
    k = np.atleast_1d(k)
    b = np.multiply(k, _poly(z))
    a = _poly(p)
    a = np.atleast_1d(np.asarray(a))
    return b, a


def _cplxreal(z):
    """``scipy.signal._filter_design._cplxreal`` (default tolerance)."""
    z = np.atleast_1d(z)
    if z.size == 0:
        return z, z
    if z.ndim != 1:
        raise ValueError("_cplxreal only accepts 1-D input")
    tol = 100 * np.finfo((1.0 * z).dtype).eps
    # Sort by real part, magnitude of imaginary part (speed up further sorting)
    z = z[np.lexsort((abs(z.imag), z.real))]
    # Split reals from conjugate pairs
    real_indices = abs(z.imag) <= tol * abs(z)
    zr = z[real_indices].real
    if len(zr) == len(z):
        return np.array([]), zr
    z = z[~real_indices]
    zp = z[z.imag > 0]
    zn = z[z.imag < 0]
    if len(zp) != len(zn):
        raise ValueError("Array contains complex value with no matching conjugate.")
    # Find runs of (approximately) the same real part
    same_real = np.diff(zp.real) <= tol * abs(zp[:-1])
    diffs = np.diff(np.concatenate(([0], same_real, [0])))
    run_starts = np.nonzero(diffs > 0)[0]
    run_stops = np.nonzero(diffs < 0)[0]
    # Sort each run by their imaginary parts
    for i in range(len(run_starts)):
        start = run_starts[i]
        stop = run_stops[i] + 1
        for chunk in (zp[start:stop], zn[start:stop]):
            chunk[...] = chunk[np.lexsort([abs(chunk.imag)])]
    if any(abs(zp - zn.conj()) > tol * abs(zn)):
        raise ValueError("Array contains complex value with no matching conjugate.")
    # Average out numerical inaccuracy in real vs imag parts of pairs
    zc = (zp + zn.conj()) / 2
    return zc, zr


def _nearest_real_complex_idx(fro, to, which):
    """Get the next closest real or complex element based on distance"""
    order = np.argsort(np.abs(fro - to))
    if which == "any":
        return order[0]
    mask = np.isreal(fro[order])
    if which == "complex":
        mask = ~mask
    return order[np.nonzero(mask)[0][0]]


def _single_zpksos(z, p, k):
    """Create one second-order section from up to two zeros and poles"""
    sos = np.zeros(6)
    b, a = _zpk2tf(z, p, k)
    sos[3 - len(b) : 3] = b
    sos[6 - len(a) : 6] = a
    return sos


def _idx_worst(p):
    """digital: "worst" is the closest to the unit circle"""
    return np.argmin(np.abs(1 - np.abs(p)))


def _pair_section(z, p):
    """One pass of ``zpk2sos``'s loop (digital, pairing "nearest"): the section of the "worst"
    pole left and its zeros, and the poles and zeros left."""
    p1_idx = _idx_worst(p)
    p1 = p[p1_idx]
    p = np.delete(p, p1_idx)
    if np.isreal(p1) and np.isreal(p).sum() == 0:
        # Special case (1): last remaining real pole
        z1_idx = _nearest_real_complex_idx(z, p1, "real")
        z1 = z[z1_idx]
        z = np.delete(z, z1_idx)
        return _single_zpksos([z1, 0], [p1, 0], 1), z, p
    if (
        len(p) + 1 == len(z)
        and not np.isreal(p1)
        and np.isreal(p).sum() == 1
        and np.isreal(z).sum() == 1
    ):
        # Special case (2): one real pole and one real zero left: pair with a complex zero
        z1_idx = _nearest_real_complex_idx(z, p1, "complex")
        z1 = z[z1_idx]
        z = np.delete(z, z1_idx)
        return _single_zpksos([z1, z1.conj()], [p1, p1.conj()], 1), z, p
    if np.isreal(p1):
        prealidx = np.flatnonzero(np.isreal(p))
        p2_idx = prealidx[_idx_worst(p[prealidx])]
        p2 = p[p2_idx]
        p = np.delete(p, p2_idx)
    else:
        p2 = p1.conj()
    if len(z) == 0:  # no more zeros
        return _single_zpksos([], [p1, p2], 1), z, p
    z1_idx = _nearest_real_complex_idx(z, p1, "any")
    z1 = z[z1_idx]
    z = np.delete(z, z1_idx)
    if not np.isreal(z1):
        return _single_zpksos([z1, z1.conj()], [p1, p2], 1), z, p
    if len(z) == 0:
        return _single_zpksos([z1], [p1, p2], 1), z, p
    z2_idx = _nearest_real_complex_idx(z, p1, "real")
    z2 = z[z2_idx]
    z = np.delete(z, z2_idx)
    return _single_zpksos([z1, z2], [p1, p2], 1), z, p


def _zpk2sos(z, p, k):
    """``scipy.signal.zpk2sos`` for a digital filter, pairing "nearest"."""
    z, p = map(np.asarray, (z, p))
    k = np.asarray(k)
    if len(z) == len(p) == 0:
        return np.asarray([[k, 0.0, 0.0, 1.0, 0.0, 0.0]])
    # ensure we have the same number of poles and zeros, and make copies
    p = np.concatenate((p, np.zeros(max(len(z) - len(p), 0))))
    z = np.concatenate((z, np.zeros(max(len(p) - len(z), 0))))
    n_sections = (max(len(p), len(z)) + 1) // 2
    if len(p) % 2 == 1:
        p = np.concatenate((p, [0.0]))
        z = np.concatenate((z, [0.0]))
    # Ensure we have complex conjugate pairs
    z = np.concatenate(_cplxreal(z))
    p = np.concatenate(_cplxreal(p))
    if not np.isreal(k):
        raise ValueError("k must be real")
    k = k.real
    sos = np.zeros((n_sections, 6))
    # Construct the system, reversing order so the "worst" are last
    for si in range(n_sections - 1, -1, -1):
        sos[si], z, p = _pair_section(z, p)
    assert len(p) == len(z) == 0  # we've consumed all poles and zeros
    # put gain in first sos
    sos[0][:3] *= k
    return sos


def butter_highpass_sos(fc: float, fs: float, N: int = ORDER) -> np.ndarray:
    """``scipy.signal.butter(N, fc, btype="highpass", fs=fs, output="sos")``, bit for bit."""
    Wn = np.asarray(fc, dtype=np.float64)
    if not np.isscalar(fs):
        raise ValueError("Sampling frequency fs must be a single scalar.")
    fs = float(fs)
    Wn = Wn / (fs / 2)
    if np.any(Wn <= 0):
        raise ValueError("filter critical frequencies must be greater than 0")
    z, p, k = _buttap(N)
    if np.any(Wn <= 0) or np.any(Wn >= 1):
        raise ValueError(
            f"Digital filter critical frequencies must be 0 < Wn < fs/2 (fs={fs} -> fs/2={fs / 2})"
        )
    fs = 2.0
    warped = 2 * fs * np.tan(np.pi * Wn / fs)
    z, p, k = _lp2hp_zpk(z, p, k, wo=warped)
    z, p, k = _bilinear_zpk(z, p, k, fs=fs)
    return _zpk2sos(z, p, k)


# --- the filtering: sosfiltfilt(sos, x, axis=-1) (padtype "odd", default padlen) ---------------


def _companion(a):
    """``scipy.linalg.companion`` (1-D ``a`` with ``a[0] != 0``, as :func:`_lfilter_zi` makes
    it)."""
    a = np.atleast_1d(a)
    n = a.shape[-1]
    first_row = -a[..., 1:] / (1.0 * a[..., 0:1])
    c = np.zeros(a.shape[:-1] + (n - 1, n - 1), dtype=first_row.dtype)
    c[..., 0, :] = first_row
    c[..., np.arange(1, n - 1), np.arange(0, n - 2)] = 1
    return c


def _lfilter_zi(b, a):
    """``scipy.signal.lfilter_zi`` (1-D ``b``, ``a``)."""
    b = np.atleast_1d(np.asarray(b))
    a = np.atleast_1d(np.asarray(a))
    while a.shape[0] > 1 and a[0] == 0.0:
        a = a[1:]
    if a.size < 1:
        raise ValueError("There must be at least one nonzero `a` coefficient.")
    if a[0] != 1.0:
        # Normalize the coefficients so a[0] == 1.
        b = b / a[0]
        a = a / a[0]
    n = max(a.shape[0], b.shape[0])
    # Pad a or b with zeros so they are the same length.
    if a.shape[0] < n:
        a = np.concatenate((a, np.zeros(n - a.shape[0], dtype=a.dtype)))
    elif b.shape[0] < n:
        b = np.concatenate((b, np.zeros(n - b.shape[0], dtype=b.dtype)))
    dt = np.result_type(a, b)
    IminusA = np.eye(n - 1) - _companion(a).T
    IminusA = np.asarray(IminusA, dtype=dt)
    B = b[1:] - a[1:] * b[0]
    # Solve zi = A*zi + B (numpy's 1-D right-hand side: the gufunc scipy's array API calls)
    return np.linalg.solve(IminusA, B)


def _sosfilt_zi(sos):
    """``scipy.signal.sosfilt_zi``."""
    n_sections = sos.shape[0]
    zi = np.empty((n_sections, 2), dtype=sos.dtype)
    scale = 1.0
    for section in range(n_sections):
        b = sos[section, :3]
        a = sos[section, 3:]
        zi[section, ...] = scale * _lfilter_zi(b, a)
        # b.sum()/a.sum() is H(1), this section's gain at omega=0
        scale *= np.sum(b) / np.sum(a)
    return zi


def _odd_ext(x, n: int):
    """``scipy.signal._arraytools.odd_ext`` along the last axis."""
    if n < 1:
        return x
    if n > x.shape[-1] - 1:
        raise ValueError(
            f"The extension length n ({n}) is too big. "
            f"It must not exceed x.shape[axis]-1, which is {x.shape[-1] - 1}."
        )
    left_end = x[..., 0:1]
    left_ext = x[..., n:0:-1]
    right_end = x[..., -1:]
    right_ext = x[..., -2 : -(n + 2) : -1]
    return np.concatenate((2 * left_end - left_ext, x, 2 * right_end - right_ext), axis=-1)


def _sosfilt_rows_py(sos, x, zi):
    """scipy's compiled ``_sosfilt`` loop: filters each row of ``x`` (2-D, C order) in place,
    from and into the states ``zi`` (rows, sections, 2)."""
    n_signals, n_samples = x.shape
    n_sections = sos.shape[0]
    for i in range(n_signals):
        for n in range(n_samples):
            x_cur = x[i, n]
            for s in range(n_sections):
                x_new = sos[s, 0] * x_cur + zi[i, s, 0]
                zi[i, s, 0] = sos[s, 1] * x_cur - sos[s, 4] * x_new + zi[i, s, 1]
                zi[i, s, 1] = sos[s, 2] * x_cur - sos[s, 5] * x_new
                x_cur = x_new
            x[i, n] = x_cur


_COMPILED = None


def _sosfilt_rows():
    """:func:`_sosfilt_rows_py` compiled (numba, no ``fastmath``), cached where the simulator's
    loop is (:func:`hapticlib.sim.kernel.configure_cache`, called first)."""
    global _COMPILED
    if _COMPILED is None:
        from numba import njit

        from .kernel import configure_cache

        configure_cache()
        compiled = njit(cache=False, nogil=True)(_sosfilt_rows_py)
        compiled.enable_caching()
        _COMPILED = compiled
    return _COMPILED


def _sosfilt(sos, x, zi):
    """``scipy.signal.sosfilt(sos, x, axis=-1, zi=zi)`` for float64: ``(y, zf)``."""
    n_sections = sos.shape[0]
    zi = np.array(zi, dtype=np.float64)  # a copy to work in place
    axis = x.ndim - 1
    zi = np.moveaxis(zi, (0, axis + 1), (-2, -1))
    x_shape, zi_shape = x.shape, zi.shape
    x = np.reshape(x, (-1, x.shape[-1]))
    x = np.array(x, np.float64, order="C")  # make a copy, can modify in place
    zi = np.ascontiguousarray(np.reshape(zi, (-1, n_sections, 2)))
    _sosfilt_rows()(sos, x, zi)
    x = x.reshape(x_shape)
    zi = zi.reshape(zi_shape)
    zi = np.moveaxis(zi, (-2, -1), (0, axis + 1))
    return x, zi


def sosfiltfilt(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, x, axis=-1)`` (odd padding of the default length), bit
    for bit, for float64 ``sos`` and ``x``."""
    sos = np.atleast_2d(np.asarray(sos, dtype=np.float64))
    if sos.ndim != 2 or sos.shape[1] != 6:
        raise ValueError("sos array must be shape (n_sections, 6)")
    if not np.all(sos[:, 3] == 1):
        raise ValueError("sos[:, 3] should be all ones")
    n_sections = sos.shape[0]
    x = np.asarray(x)
    if x.ndim == 0:
        raise ValueError("x must be at least 1-D")
    if np.result_type(sos, x) != np.float64:  # scipy's result_type with the sections
        raise TypeError(f"only real signals are supported (float64 filtering), not {x.dtype}")
    ntaps = 2 * n_sections + 1
    ntaps -= min((sos[:, 2] == 0).sum(), (sos[:, 5] == 0).sum())
    edge = ntaps * 3
    if x.shape[-1] <= edge:
        raise ValueError(
            f"The length of the input vector x must be greater than padlen, which is {edge}."
        )
    ext = _odd_ext(x, edge)
    zi = _sosfilt_zi(sos)  # shape (n_sections, 2) --> (n_sections, ..., 2)
    zi = zi.reshape([n_sections] + [1] * (x.ndim - 1) + [2])
    x_0 = ext[..., :1]
    y, _ = _sosfilt(sos, ext, zi * x_0)
    y_0 = y[..., -1:]
    y, _ = _sosfilt(sos, y[..., ::-1], zi * y_0)
    y = y[..., ::-1]
    if edge > 0:
        y = y[..., edge:-edge]
    return y


def highpass(x: np.ndarray, fc: float, T: float) -> np.ndarray:
    """``sosfiltfilt(butter(4, fc, btype="highpass", fs=1/T, output="sos"), x, axis=-1)``."""
    return sosfiltfilt(butter_highpass_sos(fc, 1.0 / T), x)
