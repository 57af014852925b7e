"""A long chain's eigenvalues in O(n²) (:func:`chain_eigenvalues`), for its modes
(:mod:`hapticlib.model.chain_modes`, whose docstring gives the method and its checks): the
``2n`` roots of ``det(M λ² + B λ + K)`` together by the Ehrlich-Aberth iteration, its Newton
correction from the pivots of the tridiagonal elimination, started from the undamped modes
(Sturm-count bisection and twisted eigenvectors) with their modal damping."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .device import Device

__all__ = ["chain_eigenvalues"]

_EPS = np.finfo(float).eps

#: Jacobi sweeps of the Ehrlich-Aberth iteration (every root at once, as arrays) while more than
#: this many roots are left; the last ones by Gauss-Seidel sweeps, a root at a time, each seeing
#: the others' newest values (which settles the few that simultaneous sweeps can leave circling
#: one another, as in a heavily damped chain whose modal damping is a poor start).
_JACOBI_MIN_ACTIVE = 16
_JACOBI_SWEEPS = 40
_SEIDEL_SWEEPS = 100
#: A root has converged when its step is at its rounding, or when the steps stop decreasing (the
#: noise of ``p/p'`` near the root) below this relative size.
_STALL = 1e-10


def _params(device: Device):
    m = np.asarray(device.masses, dtype=float)
    k = np.asarray(device.stiffness, dtype=float)
    b = np.asarray(device.damping, dtype=float)
    return m, k, b, float(device.ground_damping)


def _chain_diagonals(c, n: int, ground: float = 0.0):
    """Diagonal and off-diagonal of the chain matrix of elements ``c`` (``K`` or ``B``)."""
    diag = np.zeros(n)
    diag[:-1] += c
    diag[1:] += c
    diag[-1] += ground
    return diag, -np.asarray(c, dtype=float)


def _row_norm(c, ground: float = 0.0) -> float:
    """The infinity norm (largest row sum of magnitudes) of the chain matrix of elements ``c``,
    a bound on its 2-norm (it is symmetric)."""
    c = np.abs(np.asarray(c, dtype=float))
    rows = np.zeros(c.size + 1)
    rows[:-1] += 2 * c
    rows[1:] += 2 * c
    rows[-1] += abs(ground)
    return float(rows.max())


#: Sturm-sequence passes of the undamped modes' bisection, after the first on a grid of ``4n``
#: shifts (which brackets each eigenvalue ``ω²`` to a factor ``(1/eps)^(1/4n)``): each halves the
#: bracket's logarithm.
_BISECTIONS = 10


def _sturm_counts(a, e2, x) -> np.ndarray:
    """The number of eigenvalues below each shift ``x`` of the symmetric tridiagonal matrix of
    diagonal ``a`` and squared off-diagonal ``e2`` (the negative pivots of ``T - x I``)."""
    d = a[0] - x
    count = (d < 0).astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(1, a.size):
            d = (a[i] - x) - e2[i - 1] / d  # a zero pivot gives -inf, then 0: IEEE's own guard
            count += d < 0
    return count


def _twisted_undamped(m, k, w2) -> np.ndarray:
    """The eigenvectors ``u`` of ``K - w2 M`` at each (near-)eigenvalue ``w2``, ``(n, len(w2))``,
    twisted as in :func:`chain_modes` (real: ``μ² = -w2``, no dampers)."""
    n = m.size
    p = w2.size
    with np.errstate(all="ignore"):
        W = np.empty((n, p))
        t = np.empty((n - 1, p))
        r = np.empty((n - 1, p))
        W[0] = -m[0] * w2
        for i in range(n - 1):
            np.divide(k[i], W[i] + k[i], out=t[i])
            W[i + 1] = t[i] * W[i] - m[i + 1] * w2
        Z = -m[n - 1] * w2
        best = np.abs(W[n - 1]) / (np.abs(W[n - 1] - Z) + np.abs(Z))
        best[~np.isfinite(best)] = np.inf
        twist = np.full(p, n - 1)
        for i in range(n - 2, -1, -1):
            np.divide(k[i], Z + k[i], out=r[i])
            rZ = r[i] * Z
            rel = np.abs(W[i] + rZ) / (np.abs(W[i]) + np.abs(rZ))
            better = rel < best
            best[better] = rel[better]
            twist[better] = i
            Z = rZ - m[i] * w2
        u = np.ones((n, p))
        for i in range(n - 2, -1, -1):
            np.multiply(u[i + 1], t[i], out=u[i], where=i < twist)
        for i in range(n - 1):
            np.multiply(u[i], r[i], out=u[i + 1], where=i >= twist)
    return u


def _initial_guesses(m, k, b, bg) -> np.ndarray:
    """The ``2n`` roots of the undamped modes with their modal damping (to first order):
    ``λ² + c λ + ω² = 0`` for each mass-normalized mode ``(ω, φ)``, ``c = φ^T M^-1/2 B M^-1/2
    φ``; the translation's root (``ω = 0``, its ``+`` root) exactly 0 and first.

    The modes in numpy's elementwise arithmetic alone, vectorized over the modes: ``ω²`` by
    bisection on Sturm counts (of ``M^-1/2 K M^-1/2``), to a part in 10^5 or so, each shape the
    twisted vector of ``K - ω² M`` there, and ``ω²`` then its Rayleigh quotient. No LAPACK: a
    dense symmetric eigensolver calls threaded BLAS, which on a machine whose other core is busy
    waits for it (1.4 s instead of 4 ms at 256 masses, seen), where eq. (2) calls none."""
    n = m.size
    r = 1.0 / np.sqrt(m)
    kd, ko = _chain_diagonals(k, n)
    a = kd * r * r  # M^-1/2 K M^-1/2
    e = ko * r[:-1] * r[1:]
    e2 = e * e
    top = float(np.max(a + np.concatenate([[0.0], np.abs(e)]) + np.concatenate([np.abs(e), [0.0]])))
    grid = top * np.geomspace(_EPS, 1.0, 4 * n)
    counts = _sturm_counts(a, e2, grid)
    j = np.arange(1, n)  # the flexible modes; 0 is the translation
    hi_i = np.searchsorted(counts, j + 1, side="left")  # the first shift with count > j
    hi = np.where(hi_i < grid.size, grid[np.minimum(hi_i, grid.size - 1)], top)
    lo = np.where(hi_i > 0, grid[np.maximum(hi_i - 1, 0)], _EPS * top * 1e-3)
    for _ in range(_BISECTIONS):
        mid = np.sqrt(lo * hi)
        up = _sturm_counts(a, e2, mid) > j
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    w2 = np.concatenate([[0.0], np.sqrt(lo * hi)])
    # each mode's shape: the twisted vector of K - w2 M (as chain_modes, undamped: real), then its
    # Rayleigh quotient for w2 and its modal damping u^T B u / u^T M u
    u = _twisted_undamped(m, k, w2[1:])
    uMu = np.einsum("i,ij,ij->j", m, u, u)
    du = u[:-1] - u[1:]
    w2 = np.concatenate([[0.0], np.einsum("i,ij,ij->j", k, du, du) / uMu])
    c = (np.einsum("i,ij,ij->j", b, du, du) + bg * u[-1] ** 2) / uMu
    c = np.where(np.isfinite(c) & np.isfinite(w2[1:]), c, 0.0)
    w2 = np.where(np.isfinite(w2), w2, 0.0)
    c = np.concatenate([[bg / m.sum()], c])
    disc = np.sqrt((0.25 * c * c - w2).astype(complex))
    lam = np.concatenate([-0.5 * c + disc, -0.5 * c - disc])
    lam[0] = 0.0
    return lam


def _newton(m, k, b, bg, lam):
    """``p(λ)/p'(λ)`` of ``p = det(M λ² + B λ + K)`` at each ``λ`` (an array), from the pivots of
    the elimination from the handle: ``W_0 = m_0 λ²``, ``d_i = W_i + c_i``, ``W_{i+1} = m_{i+1} λ²
    + (c_i/d_i) W_i`` (plus ``b_g λ`` at the last mass), ``d_{n-1} = W_{n-1}``; ``p`` is ``Π d_i``
    and ``p'/p = Σ d_i'/d_i``."""
    n = m.size
    lam2 = lam * lam
    W = m[0] * lam2
    dW = 2.0 * m[0] * lam
    S = np.zeros_like(lam)
    for i in range(n - 1):
        c = k[i] + b[i] * lam
        d = W + c
        dd = dW + b[i]
        S += dd / d
        t = c / d
        dt = (b[i] - t * dd) / d
        dW = (2.0 * m[i + 1]) * lam + dt * W + t * dW
        W = m[i + 1] * lam2 + t * W
    W = W + bg * lam
    dW = dW + bg
    S += dW / W
    return 1.0 / S


def _newton_one(m, k, b, bg, lam: complex) -> complex:
    """:func:`_newton` at one ``λ``, in Python's complex arithmetic (faster so for one root than
    as an array): 0 at an exact root, ``nan`` on a pivot's pole."""
    n = len(m)
    lam2 = lam * lam
    W = m[0] * lam2
    dW = 2.0 * m[0] * lam
    S = 0j
    try:
        for i in range(n - 1):
            c = k[i] + b[i] * lam
            d = W + c
            dd = dW + b[i]
            S += dd / d
            t = c / d
            dt = (b[i] - t * dd) / d
            dW = 2.0 * m[i + 1] * lam + dt * W + t * dW
            W = m[i + 1] * lam2 + t * W
        W += bg * lam
        dW += bg
        if W == 0:
            return 0j
        S += dW / W
        return 1.0 / S
    except (ZeroDivisionError, OverflowError):
        return complex("nan")


def _nudge(x):
    """A start a little away from ``x`` (an estimate on a pivot's pole, where ``p/p'`` is not a
    number)."""
    return x * (1.0 + 2.0**-20) + 2.0**-20


def chain_eigenvalues(device: Device):
    """The ``2n`` eigenvalues of the chain's state matrix (the roots of ``det(M λ² + B λ + K)``)
    by the Ehrlich-Aberth iteration, the translation's exactly 0 and first; ``None`` if the
    iteration does not converge, or if the chain has no ground damper (a double root at 0: the
    dense route's business)."""
    m, k, b, bg = _params(device)
    if not bg > 0 or m.size < 2:
        return None
    lam = _initial_guesses(m, k, b, bg)
    size = lam.size
    # distinct starting points (two modes may start alike): move exact repeats apart
    order = np.argsort(lam.real + 1e-3 * lam.imag)
    same = np.flatnonzero(lam[order][1:] == lam[order][:-1])
    if same.size:
        scale = np.abs(lam).max()
        lam[order[same + 1]] += 1e-6 * scale * (1 + 1j) * (1 + np.arange(same.size))
    active = np.ones(size, dtype=bool)
    active[0] = False  # the translation, exact
    last = np.full(size, np.inf)
    with np.errstate(all="ignore"):
        for _ in range(_JACOBI_SWEEPS):
            idx = np.flatnonzero(active)
            if idx.size <= _JACOBI_MIN_ACTIVE:
                break
            x = lam[idx]
            N = _newton(m, k, b, bg, x)
            diff = x[:, None] - lam[None, :]
            diff[np.arange(idx.size), idx] = np.inf  # no self-term
            delta = N / (1.0 - N * (1.0 / diff).sum(axis=1))
            ok = np.isfinite(delta)
            step = np.abs(delta)
            lam[idx] = np.where(ok, x - delta, _nudge(x))
            done = ok & (
                (step <= 4 * _EPS * np.abs(x))
                | ((step >= 0.5 * last[idx]) & (step <= _STALL * np.abs(x)))
            )
            last[idx] = np.where(ok, step, np.inf)
            active[idx[done]] = False
    ml, kl, bl = m.tolist(), k.tolist(), b.tolist()
    roots = lam.tolist()
    todo = np.flatnonzero(active).tolist()
    for _ in range(_SEIDEL_SWEEPS):
        if not todo:
            break
        for i in list(todo):
            x = roots[i]
            N = _newton_one(ml, kl, bl, bg, x)
            try:
                sigma = sum(1.0 / (x - roots[j]) for j in range(size) if j != i)
                delta = N / (1.0 - N * sigma)
            except (ZeroDivisionError, OverflowError):
                delta = complex("nan")
            if not abs(delta) < float("inf"):  # nan or inf
                roots[i], last[i] = _nudge(x), np.inf
                continue
            roots[i] = x - delta
            step = abs(delta)
            if step <= 4 * _EPS * abs(x) or (step >= 0.5 * last[i] and step <= _STALL * abs(x)):
                todo.remove(i)
            last[i] = step
    if todo:
        return None
    lam = np.array(roots, dtype=complex)
    return lam if np.all(np.isfinite(lam)) else None
