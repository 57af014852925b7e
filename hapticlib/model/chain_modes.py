"""A long chain's modes in O(n²), and its exact zero-order-hold response from them.

The sampled model's actuator column (:mod:`hapticlib.model.discretize`) is the exact ZOH
equivalent ``C (zI - e^{AT})^{-1} \\int_0^T e^{At} dt\\, b`` of the chain. The dense route,
:func:`~hapticlib.model.zdomain.zoh_columns`, evaluates it through a dense eigendecomposition
of the ``2n x 2n`` state matrix ``A``, an SVD for the condition of its eigenvectors and
``2n x points`` temporaries: for 256 masses seconds, where eq. (2) takes tens of milliseconds.
This module computes the same modal sum from the chain's tridiagonal structure:

* **the eigenvalues** are the ``2n`` roots of ``p(λ) = det(M λ² + B λ + K)``, found together by
  the Ehrlich-Aberth iteration (Bini, Gemignani & Tisseur 2005; Bini & Noferini 2013), whose
  Newton correction ``p/p' = 1 / Σ_i d_i'/d_i`` comes from the pivots ``d_i`` of the
  tridiagonal elimination, the dynamic-stiffness recursion of the eq. (2) responses (O(n) a
  root, nothing cancels at low frequency), started from the undamped modes with their modal
  damping. The translation ``λ = 0`` is exact (``K 1 = 0``), and kept so, with its eigenvector
  ``1``: the dense route makes the same correction (:func:`~hapticlib.model.zdomain.exact_zeros`);
* **the eigenvectors** ``u_k`` of ``M μ_k² + B μ_k + K`` (complex symmetric: left and right
  alike) are twisted ones (Parlett & Dhillon 2000), the ratios of the recursion from the handle
  above the twist and of the recursion from the actuator below it; the residues follow from
  ``H(s) = (M s² + B s + K)^{-1} ≈ u_k u_k^T / q_k / (s - μ_k)``, ``q_k = u_k^T (2 M μ_k + B)
  u_k``;
* **the condition of the eigenvectors**, which the dense route requires below ``1e8`` (an SVD)
  before it trusts a modal sum, is here the Frobenius condition number of the same matrix (the
  unit-column eigenvectors of ``A``), ``sqrt(2n Σ_k κ_k²)``: exact from the eigenvalues' own
  condition numbers ``κ_k = |w_k| |v_k| / |w_k^H v_k|`` (the right eigenvector of ``A`` is
  ``v_k = (u_k, μ_k u_k)``, the left ``w_k^H = (u_k^T (μ_k M + B), u_k^T M)``), and never below
  the 2-norm condition (nor above it by more than ``2n`` times), so that the bound means what
  it means there, conservatively;
* **the sum** ``Σ_k R_k φ_k / ((z - 1) - expm1(μ_k T))`` (the dense route's formula) is taken
  over blocks of frequencies: no temporary is ``2n x points``.

Everything is numpy's elementwise arithmetic (and ``vecdot``): no LAPACK, no threaded BLAS,
which on a busy machine waits for a core (eq. (2) calls none either). Every result is checked,
and :func:`chain_zoh_columns` returns ``None`` where a check fails, for the caller to take the
dense route: every root converged (its last step at its rounding, or at most ``1e-10`` of it
where the steps stop decreasing), every eigenpair's backward error (Tisseur 2000) within
``1024 n eps``, the roots distinct (further apart than twice their convergence, so that the
``2n`` estimates are ``2n`` different roots), the condition below the dense route's bound, and
everything finite. A chain without a ground damper (a double root at 0) is the dense route's.

References
----------
D. A. Bini, L. Gemignani, F. Tisseur, "The Ehrlich-Aberth method for the nonsymmetric
tridiagonal eigenvalue problem", SIAM J. Matrix Anal. Appl. 27(1), 153-175, 2005.
D. A. Bini, V. Noferini, "Solving polynomial eigenvalue problems by means of the Ehrlich-Aberth
method", Linear Algebra Appl. 439(4), 1130-1149, 2013.
B. N. Parlett, I. S. Dhillon, "Relatively robust representations of symmetric tridiagonals",
Linear Algebra Appl. 309, 121-151, 2000 (twisted factorizations).
F. Tisseur, "Backward error and condition of polynomial eigenvalue problems", Linear Algebra
Appl. 309, 339-361, 2000.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from .device import Device

from .chain_roots import _STALL, _params, _row_norm, chain_eigenvalues

__all__ = [
    "ChainModes",
    "chain_eigenvalues",
    "chain_modes",
    "chain_zoh_columns",
    "MODES_MIN_MASSES",
]

#: From this many masses on, the sampled model's exact hold is taken from the chain's modes here
#: (:func:`chain_zoh_columns`); below it, the dense eigendecomposition of
#: :func:`~hapticlib.model.zdomain.zoh_columns` is as fast, and its results are the ones the
#: book's data hold (chains of 1 to 8 masses).
MODES_MIN_MASSES = 16

#: The dense route's bound on the eigenvectors' condition (:func:`~hapticlib.model.zdomain.
#: zoh_columns`): above it a modal sum is not trusted.
COND_LIMIT = 1e8

_EPS = np.finfo(float).eps
#: The largest relative backward error of an eigenpair, in units of ``n eps`` (the recursion's
#: own rounding is a few): a larger one is a root the iteration did not converge to.
_RESIDUAL = 1024
#: Frequencies x modes per block of the modal sum (complex numbers): 1 MB a temporary.
_BLOCK_ELEMENTS = 1 << 16


class ChainModes(NamedTuple):
    """The modes of a chain (:func:`chain_modes`); ``k`` indexes the ``2n`` modes, the
    translation first."""

    #: ``(2n,)`` the eigenvalues, 1/s
    mu: np.ndarray
    #: ``(n, 2n)`` the eigenvectors ``u_k`` of ``M μ_k² + B μ_k + K``, twisted (``u_k[r_k] = 1``)
    U: np.ndarray
    #: ``(2n,)`` ``q_k = u_k^T (2 M μ_k + B) u_k``
    q: np.ndarray
    #: the Frobenius condition number of the unit-column eigenvector matrix of ``A``
    cond: float
    #: ``(2n,)`` the twist ``r_k`` of each eigenvector
    twist: np.ndarray
    #: ``(2n,)`` the force ``c_e (u_e - u_{e+1})`` in the element ``e`` asked for, or None
    force: np.ndarray | None


def chain_modes(device: Device, lam=None, element: int | None = None) -> ChainModes | None:
    """The chain's modes (:class:`ChainModes`) at its eigenvalues ``lam`` (by default
    :func:`chain_eigenvalues`'s), and the force in ``element`` (0-based) in each mode's shape;
    ``None`` where a check fails (see the module's docstring).

    With ``c_i = k_i + b_i μ``: from the handle ``W_0 = m_0 μ²``, ``t_i = c_i/(c_i + W_i)``,
    ``W_{i+1} = m_{i+1} μ² + t_i W_i`` (``+ b_g μ`` at the last mass); from the actuator
    ``Z_{n-1} = m_{n-1} μ² + b_g μ``, ``r_i = c_i/(c_i + Z_{i+1})``, ``Z_i = m_i μ² + r_i
    Z_{i+1}``. A solution of the rows above mass ``i + 1`` has ``u_i = t_i u_{i+1}``, one of the
    rows below mass ``i`` has ``u_{i+1} = r_i u_i``, and ``γ_r = W_r + r_r Z_{r+1}`` is the
    whole chain's dynamic stiffness at mass ``r`` (``1/H_rr``), zero at an eigenvalue. The
    eigenvector takes ``u_r = 1`` at the twist ``r`` where ``|γ_r|`` is smallest against its
    terms, the ratios ``t`` above it and ``r`` below: each recursion runs towards where the mode
    is large, so that a mode localized at one end does not come back as the solution that grows
    towards the other. The force in element ``e`` is ``-W_e u_e`` above the twist (what
    accelerates the masses above) and ``Z_{e+1} u_{e+1}`` below it: no difference of
    neighbouring displacements.

    Arrays of ``n x 2n`` are kept to a few (the ratios, the eigenvectors), whatever the grid.
    """
    m, k, b, bg = _params(device)
    n = m.size
    if lam is None:
        lam = chain_eigenvalues(device)
    if lam is None or n < 2:
        return None
    mu = np.asarray(lam, dtype=complex)
    nm = mu.size
    with np.errstate(all="ignore"):
        mu2 = mu * mu
        W = np.empty((n, nm), dtype=complex)
        t = np.empty((n - 1, nm), dtype=complex)
        r = np.empty((n - 1, nm), dtype=complex)
        np.multiply(m[0], mu2, out=W[0])
        for i in range(n - 1):
            c = k[i] + b[i] * mu
            np.divide(c, W[i] + c, out=t[i])
            np.multiply(t[i], W[i], out=W[i + 1])
            W[i + 1] += m[i + 1] * mu2
        Z = m[n - 1] * mu2 + bg * mu
        W[n - 1] += bg * mu
        # the twist: the smallest |gamma_r| against its terms, r = n - 1 first (gamma = W_{n-1},
        # its terms t_{n-2} W_{n-2} and Z_{n-1})
        best = np.abs(W[n - 1]) / (np.abs(W[n - 1] - Z) + np.abs(Z))
        best[~np.isfinite(best)] = np.inf
        twist = np.full(nm, n - 1)
        Z_next = None  # Z_{e+1}
        for i in range(n - 2, -1, -1):
            if element is not None and i == element:
                Z_next = Z.copy()
            c = k[i] + b[i] * mu
            np.divide(c, Z + c, out=r[i])
            rZ = r[i] * Z
            rel = np.abs(W[i] + rZ) / (np.abs(W[i]) + np.abs(rZ))
            better = rel < best
            best[better] = rel[better]
            twist[better] = i
            Z = rZ
            Z += m[i] * mu2
        twist[0] = n - 1  # the translation: u = 1 exactly
        # u_r = 1; u_i = t_i u_{i+1} above r, u_{i+1} = r_i u_i below
        U = np.ones((n, nm), dtype=complex)
        for i in range(n - 2, -1, -1):
            np.multiply(U[i + 1], t[i], out=U[i], where=i < twist)
        for i in range(n - 1):
            np.multiply(U[i], r[i], out=U[i + 1], where=i >= twist)
        U[:, 0] = 1.0
        del t, r
        force = None
        if element is not None:
            e = element
            force = np.where(e < twist, -W[e] * U[e], Z_next * U[e + 1])
            force[0] = 0.0  # the translation strains no element
        del W
        # q = u^T (2 M mu + B) u; |u|, |(mu M + B) u| and |M u| (the eigenvectors of A); the
        # residual (mu^2 M + mu B + K) u
        du = U[:-1] - U[1:]
        BU = np.zeros_like(U)  # B u
        x = b[:, None] * du
        BU[:-1] += x
        BU[1:] -= x
        BU[-1] += bg * U[-1]
        MU = m[:, None] * U
        q = 2.0 * mu * np.einsum("ij,ij->j", U, MU) + np.einsum("ij,ij->j", U, BU)
        q[0] = bg  # the translation: 1^T B 1 = b_g exactly
        u2 = _squares(U)
        mm2 = _squares(MU)
        MB = np.multiply(MU, mu, out=MU)  # (mu M + B) u, in M u's place
        MB += BU
        del BU
        w2 = _squares(MB) + mm2
        TU = np.multiply(MB, mu, out=MB)  # mu^2 M + mu B, then + K
        np.multiply(k[:, None], du, out=du)
        TU[:-1] += du
        TU[1:] -= du
        res = np.sqrt(_squares(TU))
        del TU, du, MB, MU
        res[0] = 0.0
        amu = np.abs(mu)
        kappa2 = u2 * (1.0 + amu * amu) * w2 / np.abs(q) ** 2
        cond = float(np.sqrt(nm * kappa2.sum()))
        # the backward errors (Tisseur 2000): |T(mu) u| / ((|mu|^2 |M| + |mu| |B| + |K|) |u|)
        scale = (amu * amu * m.max() + amu * _row_norm(b, bg) + _row_norm(k)) * np.sqrt(u2)
        # the roots distinct: each is within its last step of a root (converged: at most _STALL
        # of its size), so two estimates further apart than twice that are two roots
        apart = np.abs(mu[:, None] - mu) > 4 * _STALL * np.maximum(amu[:, None], amu)
        np.fill_diagonal(apart, True)
    if not (np.isfinite(cond) and cond < COND_LIMIT):
        return None
    if not np.all(res <= _RESIDUAL * n * _EPS * scale) or not apart.all():
        return None
    if not (np.all(np.isfinite(U)) and np.all(np.isfinite(q)) and np.all(q != 0)):
        return None
    if force is not None and not np.all(np.isfinite(force)):
        return None
    return ChainModes(mu, U, q, cond, twist, force)


def _squares(X) -> np.ndarray:
    """``Σ_i |X_ij|²`` for each column, without a temporary."""
    return np.einsum("ij,ij->j", X.real, X.real) + np.einsum("ij,ij->j", X.imag, X.imag)


def chain_zoh_columns(device: Device, w, e: int | None = None, sign: float = 1.0):
    """The exact ZOH responses per ``F_d`` of ``v_h``, ``x_d`` and, given the load cell's element
    ``e`` (0-based) and ``sign`` (:func:`~hapticlib.model.chain.measured_force_row`),
    ``F_meas``, at ``z = e^{jwT}``, shape ``(2 or 3, nw)``: what
    :func:`~hapticlib.model.zdomain.zoh_columns` computes from the state matrix, here from the
    chain's modes (:func:`chain_modes`); ``None`` where they fail a check (the caller then takes
    the dense route)."""
    T = device.sample_time
    modes = chain_modes(device, element=e)
    if modes is None:
        return None
    mu, U, q = modes.mu, modes.U, modes.q
    # residues per F_d: the positions are -H e_n, whose residue at mu_k is -u_k u_k[n-1] / q_k;
    # v_h = mu x_h, F_meas = sign c_e (x_e - x_{e+1})
    g = -U[-1] / q
    rows = [mu * U[0] * g, U[-1] * g]
    if e is not None:
        rows.append(sign * modes.force * g)
    R = np.array(rows)
    R[0, 0] = 0.0  # the translation carries no velocity
    if e is not None:
        R[2, 0] = 0.0  # nor any force
    muT = mu * T
    em1 = np.expm1(muT)
    small = np.abs(muT) < 1e-12
    with np.errstate(all="ignore"):
        phi = np.where(small, T, em1 / np.where(small, 1.0, mu))
    R *= phi
    theta = np.asarray(w, dtype=float) * T
    zm1 = 2j * np.sin(0.5 * theta) * np.exp(0.5j * theta)  # z - 1, without cancellation
    # the sum as dot products over the modes (numpy's vecdot conjugates its first argument): a
    # matrix product would call threaded BLAS, which waits on a busy machine
    Rc = np.conj(R)[None, :, :]
    out = np.empty((zm1.size, R.shape[0]), dtype=complex)
    step = max(1, _BLOCK_ELEMENTS // mu.size)
    buf = np.empty((min(step, zm1.size), mu.size), dtype=complex)
    for j in range(0, zm1.size, step):
        z = zm1[j : j + step]
        den = buf[: z.size]
        np.subtract(z[:, None], em1, out=den)
        np.divide(1.0, den, out=den)
        np.vecdot(Rc, den[:, None, :], out=out[j : j + step])
    return out.T
