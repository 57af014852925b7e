"""The spectral radius of the exact sampled loop's maps, without their structural modes at
``z = 1`` (:func:`loop_radius`, the verdict of :mod:`hapticlib.verify.loop`'s maps): the
translations each map keeps removed exactly, the eigenvalues of many batches computed one call
for each group of maps that keep the same translations (:func:`_radii`)."""

from __future__ import annotations

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.expm import _balance

__all__ = ["STRUCTURAL_TOL", "loop_radius"]

#: An eigenvalue this close to 1 is a structural mode of the loop (see
#: :mod:`hapticlib.verify.loop`'s docstring).
STRUCTURAL_TOL = 1e-9


def _kept(A: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Which translations (rows of ``t``, ``(k, m)``) each map keeps, ``(nb, k)``: ``A t = t`` to
    the rounding of the product (``m eps |A| |t|``, times 64), far below any coupling's effect
    (a k_c of 1e-12 N/m moves ``A t`` by about 1e-15 of a unit and is kept, as it should be: it
    anchors through the coupling's deflection, not the translation)."""
    At = np.einsum("bij,kj->bki", A, t)
    scale = np.einsum("bij,kj->bki", np.abs(A), np.abs(t))
    tol = 64 * A.shape[-1] * np.finfo(float).eps * np.maximum(scale, np.abs(t)[None])
    return np.all(np.abs(At - t[None]) <= np.maximum(tol, 1e-300), axis=-1)


def loop_radius(A: np.ndarray, t: np.ndarray | None = None):
    """Spectral radius of each loop map without its structural modes at ``z = 1``.

    ``A`` is ``(m, m)`` or ``(nb, m, m)``; ``t`` a translation of
    :func:`~hapticlib.verify.loop.translation`, ``(m,)``, or several, ``(k, m)``
    (:func:`~hapticlib.verify.loop.translations`). Those each map keeps (``A t = t`` to rounding)
    are removed exactly: the eigenvalues are those of the map on the quotient by their span
    (the orthogonal complement). This is what tells a slow mode from a drift: a weak coupling
    (``k_c`` of 1e-9 N/m, say) anchors the device through its deflection, and creates a real mode
    ``1 - k_c T/b`` per sample, indistinguishable by its value from 1; with the kept translation
    removed it is a simple eigenvalue inside the circle, as it is. Then eigenvalues within
    :data:`STRUCTURAL_TOL` of 1 (conserved combinations of redundant integrating states,
    computed to rounding by a balanced eigensolver) are set apart, provided they are simple: one
    such eigenvalue is simple by itself; two or more need as many independent eigenvectors
    (from the null space of ``A - I``), else the loop drifts and the radius is ``inf``. Everything
    else counts. Returns ``(radius, structural)``: the largest ``|z|`` of the rest and the number
    of modes set apart.
    """
    A = _checks.array("A", A, dtype=float)
    single = A.ndim == 2
    A = A[None] if single else A
    m = A.shape[-1]
    if t is not None:
        t = _checks.array("t", t, dtype=float)
        t = t[None] if t.ndim == 1 else t
        if t.ndim != 2 or t.shape[1] != m:
            raise InputError(f"t must have shape ({m},) or (k, {m}), got {t.shape}")
    radius, count = _radii([(A, t)])[0]
    return (float(radius[0]), int(count[0])) if single else (radius, count)


def _radii(cases) -> list:
    """:func:`loop_radius` of several batches at once, ``cases`` a list of ``(A, t)`` (``A``
    ``(nb, m, m)``, ``t`` ``(k, m)`` or ``None``, both checked): the maps of each case are
    grouped by the translations they keep, reduced, and their eigenvalues computed one call a
    group (LAPACK's ``geev`` runs matrix by matrix, so each one's eigenvalues are those of a
    call of its own, whatever the batch: gathering the groups into one call a size would only
    add their copy). Returns ``[(radius, count), ...]``."""
    out = []
    for A, t in cases:
        nb, m, _ = A.shape
        count = np.zeros(nb, dtype=int)
        lam = np.zeros((nb, m), dtype=complex)  # the removed translations' places stay 0
        reduced = []  # (members, the reduced maps), for the structural check
        for members, j, pat in _groups(A, t):
            maps = A if members is None else A[members]
            rows = np.arange(nb) if members is None else members
            if j:  # the map on the quotient by the kept translations
                Q = _basis(t, pat)
                maps = (Q.T @ maps @ Q)[:, j:, j:]
                count[rows] += j
                reduced.append((rows, maps))
            lam[rows, : m - j] = np.linalg.eigvals(maps)
        out.append(_radius(count, lam, (A, reduced)))
    return out


def _groups(A: np.ndarray, t):
    """The maps of ``A`` grouped by the translations they keep (:func:`_kept`): ``(members, j,
    pattern)`` for each group, ``members`` the indices (``None``: all of them), ``j`` how many
    translations the group keeps (each pattern of kept translations a bit code, so that the
    groups are found on integers)."""
    if t is None:
        return [(None, 0, None)]
    kept = _kept(A, t)
    codes = kept @ (1 << np.arange(kept.shape[1]))
    if (codes == codes[0]).all():  # one pattern for the whole batch
        return [(None, int(kept[0].sum()), kept[0])]
    out = []
    for code in np.unique(codes):
        members = np.flatnonzero(codes == code)
        pat = kept[members[0]]
        out.append((members, int(pat.sum()), pat))
    return out


_BASES: dict = {}  # (t, pattern) -> the orthonormal basis of :func:`_basis`


def _basis(t: np.ndarray, pat: np.ndarray) -> np.ndarray:
    """An orthonormal basis whose first ``j`` columns span the kept translations ``t[pat]``
    (computed once for each)."""
    key = (t.shape, t.tobytes(), pat.tobytes())
    Q = _BASES.get(key)
    if Q is None:
        m = t.shape[1]
        Q, _ = np.linalg.qr(np.column_stack([t[pat].T, np.eye(m)]))
        Q = Q[:, :m]
        if len(_BASES) > 256:
            _BASES.clear()
        _BASES[key] = Q
    return Q


def _radius(count, lam, mats):
    """The radius and structural count of one batch from its eigenvalues (:func:`loop_radius`)."""
    structural = np.abs(lam - 1.0) < STRUCTURAL_TOL
    at_one = structural.sum(axis=-1)
    many = np.flatnonzero(at_one >= 2)
    mod = np.abs(lam)
    mod[structural] = 0.0
    radius = mod.max(axis=-1)
    count += at_one
    if many.size:  # two or more modes at 1 must be semi-simple: as many eigenvectors as eigenvalues
        A, reduced = mats
        M = np.array(A[many])
        for members, R in reduced:  # the reduced map, padded with zeros
            pos = np.flatnonzero(np.isin(many, members))
            if pos.size:
                rows = np.searchsorted(members, many[pos])
                k = R.shape[-1]
                M[pos] = 0.0
                M[pos, :k, :k] = R[rows]
        d = _balance(M)
        Mb = M * d[:, None, :] / d[:, :, None] - np.eye(M.shape[-1])
        sv = np.linalg.svd(Mb, compute_uv=False)
        nullity = (sv <= STRUCTURAL_TOL * np.maximum(sv[:, :1], 1.0)).sum(axis=-1)
        radius[many[nullity < at_one[many]]] = np.inf
    return radius, count
