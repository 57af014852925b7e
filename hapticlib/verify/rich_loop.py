"""The exact sampled loop closed on a network: spectral radii and critical stiffnesses.

Part of :mod:`hapticlib.verify.rich_terminations`. The plant of a network and the chain
(:mod:`hapticlib.verify.rich_networks`) is closed by the coupling's step rule and the
environment exactly as the exact loop does: with one of the loop's own environments the maps
come from :func:`hapticlib.verify.loop.loop_matrices` itself, given this plant and a carrier
chain of the right size (its own masses are never used); with a :class:`DiscreteEnvironment`
(a discrete state space at the coupling's side, such as the trapezoidal object) they are built
here the same way (:func:`_discrete_loop`). The impedance display only.

:func:`radii` evaluates a batch of networks of one structure; :func:`critical_stiffness` gives
the coupling stiffness at which each goes unstable (:data:`UNSTABLE_TOL`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..design.couplings import SpringDamperCoupling
from ..model.device import Device
from .latencies import latency
from .loop import loop_matrices, loop_radius, state_names
from .rich_networks import _batch_plant

__all__ = [
    "UNSTABLE_TOL",
    "DiscreteEnvironment",
    "DISCRETE_ENVIRONMENTS",
    "radii",
    "critical_stiffness",
]


#: A radius counts as unstable from ``1 + UNSTABLE_TOL`` on: a lossless element decoupled from
#: the loop (a tuned mass without a damper) leaves a mode on the unit circle that rounding puts
#: a few 1e-15 either side (as :data:`hapticlib.verify.loop.STRUCTURAL_TOL`, far below any growth
#: a session could see: 1e-9 per sample grows by e in 11 days).
UNSTABLE_TOL = 1e-9


@functools.cache
def _carrier(half: int, T: float) -> Device:
    """A chain of ``half`` masses: only its size and sample time are used (the plant is given)."""
    return Device([1.0] * half, [1.0] * (half - 1), [0.0] * (half - 1), 0.0, T, name="carrier")


def _env_kwargs(environment, k_wall, m_o, k_o) -> dict:
    from .. import paper

    extra = {}
    if environment == "wall":
        extra["k_wall"] = paper.K_OBJ.value if k_wall is None else k_wall
    if environment in ("free_constraint", "object"):
        extra["m_e"] = paper.M_E.value if m_o is None else m_o
    if environment == "object":
        extra["k_o"] = 0.0 if k_o is None else k_o
    return extra


@dataclass(frozen=True)
class DiscreteEnvironment:
    r"""A discrete environment at the coupling's side: ``O_e``'s velocity per the coupling's
    force ``F`` (the force on ``O_e``), a discrete state space

    .. math:: v_e(k) = C x(k) + D F(k), \qquad x(k+1) = A x(k) + B F(k),

    solved with the coupling's step (eq. 6) in the same sample, as the loop's own god-objects
    are. It is passive (for the pairing ``F(k) v_e(k)`` the coupling's ``Z_c`` is analysed in)
    where ``Re Y_e(e^{jwT}) >= 0`` and no pole lies outside the unit circle
    (:meth:`admittance`). Arrays may carry a leading batch axis.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    translation: np.ndarray | None = None

    @classmethod
    def backward_euler(cls, m, k, T: float) -> DiscreteEnvironment:
        """The loop's own resonant object (environment ``"object"``; ``k = 0`` the god-object of
        ``"free_constraint"``): mass ``m`` on a spring ``k``, backward Euler. State ``(x, v)`` of
        the last sample."""
        m, k = np.broadcast_arrays(np.asarray(m, float), np.asarray(k, float))
        den = m / T + k * T
        nb = m.shape
        A = np.zeros(nb + (2, 2))
        C = np.stack([-k / den, (m / T) / den], axis=-1)
        D = 1.0 / den
        # v = C x + D F; x' = x + T v, v' = v
        A[..., 0, 0] = 1.0 + T * C[..., 0]
        A[..., 0, 1] = T * C[..., 1]
        A[..., 1, 0] = C[..., 0]
        A[..., 1, 1] = C[..., 1]
        B = np.stack([T * D, D], axis=-1)
        t = np.array([1.0, 0.0]) if np.all(k == 0) else None
        return cls(A, B, C, D, t)

    @classmethod
    def tustin(cls, m, b, k, T: float) -> DiscreteEnvironment:
        """A mass ``m`` on a damper ``b`` and a spring ``k`` to ground, integrated by the
        trapezoidal rule (Tustin's map of ``1/(m s + b + k/s)``): passive for any
        ``m > 0, b, k >= 0``, and lossless (its energy conserved from sample to sample) for
        ``b = 0``, where the backward Euler step of the loop's objects dissipates ``k T/2``
        (a spring) and ``m (1 - cos wT)/T`` (a mass)."""
        m, b, k = np.broadcast_arrays(*(np.asarray(x, float) for x in (m, b, k)))
        nb = m.shape
        Ac = np.zeros(nb + (2, 2))
        Ac[..., 0, 1] = 1.0
        Ac[..., 1, 0] = -k / m
        Ac[..., 1, 1] = -b / m
        Bc = np.zeros(nb + (2,))
        Bc[..., 1] = 1.0 / m
        I2 = np.eye(2)
        Minv = np.linalg.inv(I2 - Ac * (T / 2))
        A = Minv @ (I2 + Ac * (T / 2))
        B = (Minv @ Bc[..., None])[..., 0] * T
        c = np.array([0.0, 1.0])
        C = 0.5 * np.einsum("j,...jk->...k", c, A + I2)
        D = 0.5 * np.einsum("j,...j->...", c, B)
        t = np.array([1.0, 0.0]) if np.all(k == 0) else None
        return cls(A, B, C, D, t)

    def admittance(self, w, T: float) -> np.ndarray:
        """``Y_e(e^{jwT}) = C (zI - A)^{-1} B + D``, ``(..., nw)``."""
        z = np.exp(1j * np.asarray(w, float) * T)
        q = self.A.shape[-1]
        M = z[:, None, None] * np.eye(q) - self.A[..., None, :, :]
        X = np.linalg.solve(M, np.broadcast_to(self.B[..., None, :, None], M.shape[:-1] + (1,)))
        return np.einsum("...q,...wq->...w", self.C, X[..., 0]) + np.asarray(self.D)[..., None]


def _discrete_loop(pl, size, coupling, env: DiscreteEnvironment, lat, T, nb):
    """The loop maps with a :class:`DiscreteEnvironment`: as
    :func:`hapticlib.verify.loop.loop_matrices` for the impedance display (the encoder's first
    difference, eq. (6) solved with the environment, the actuator's latency), ``(nb, m, m)``.
    State: the plant's (carrier layout), ``x_prev``, the coupling's ``dx``, the environment's,
    the commands held back."""
    f = lat.fraction
    if f == 0:
        Phi, G = pl[T]
        b_new, b_old = G[:, :, 0], None
    else:
        A2, B2 = pl[(1.0 - f) * T]
        A1, B1 = pl[f * T]
        Phi = A2 @ A1
        b_new, b_old = B2[:, :, 0], (A2 @ B1[:, :, 0][..., None])[..., 0]
    Ae, Be = np.broadcast_to(env.A, (nb,) + env.A.shape[-2:]), None
    q = Ae.shape[-1]
    Be = np.broadcast_to(env.B, (nb, q))
    Ce = np.broadcast_to(env.C, (nb, q))
    De = np.broadcast_to(np.asarray(env.D, float), (nb,))
    n_cmd = lat.whole + (f > 0)
    m = size + 2 + q + n_cmd
    S = np.broadcast_to(np.eye(m), (nb, m, m))
    half = size // 2
    z = S[:, :size, :]
    x_d = z[:, half - 1, :]
    x_prev, dx = S[:, size, :], S[:, size + 1, :]
    xe = S[:, size + 2 : size + 2 + q, :]
    cmd = [S[:, size + 2 + q + i, :] for i in range(n_cmd)]
    v_d = (x_d - x_prev) / T
    k_c, b_c = coupling.k_c, coupling.b_c
    g = b_c + k_c * T
    Cx = np.einsum("bq,bqm->bm", Ce, xe)
    F = (g * (v_d - Cx) + k_c * dx) / (1.0 + g * De)[:, None]
    v_e = Cx + De[:, None] * F
    new = np.zeros((nb, m, m))
    new[:, size, :] = x_d
    new[:, size + 1, :] = dx + T * (v_d - v_e)
    new[:, size + 2 : size + 2 + q, :] = Ae @ xe + Be[:, :, None] * F[:, None, :]
    applied = F if lat.whole == 0 else cmd[lat.whole - 1]
    if n_cmd:
        new[:, size + 2 + q, :] = F
        for i in range(1, n_cmd):
            new[:, size + 2 + q + i, :] = cmd[i - 1]
    chain = Phi @ z + b_new[:, :, None] * applied[:, None, :]
    if b_old is not None:
        chain += b_old[:, :, None] * cmd[lat.whole][:, None, :]
    new[:, :size, :] = chain
    return new


#: The discrete environments of the search and their parameters (beside the loop's own).
DISCRETE_ENVIRONMENTS = ("tustin_object",)


def radii(
    device: Device,
    coupling,
    networks,
    environment="pinned",
    *,
    delay=0.0,
    k_wall=None,
    m_o=None,
    k_o=None,
    b_o=None,
) -> np.ndarray:
    """The exact loop's spectral radius for each of a batch of networks of one structure (the
    same nodes and elements, other values): ``(len(networks),)``, or ``(len(coupling),
    len(networks))`` for a list of couplings (the plants are discretized once for all).

    ``environment``: one of the loop's own (:data:`hapticlib.verify.loop.LOOP_ENVIRONMENTS`, with
    ``k_wall``, ``m_o`` -- the god-object's mass, ``m_e`` there -- and ``k_o``), a
    :class:`DiscreteEnvironment`, or ``"tustin_object"`` (:meth:`DiscreteEnvironment.tustin`
    with ``m_o``, ``b_o``, ``k_o``); parameters one value or one per network. The radius is
    :func:`~hapticlib.verify.loop.loop_radius`'s, structural modes at ``z = 1`` set apart.
    """
    _checks.instance("device", device, Device)
    many = isinstance(coupling, (list, tuple))
    couplings = list(coupling) if many else [coupling]
    for c in couplings:
        _checks.instance("coupling", c, SpringDamperCoupling)
    networks = list(networks)
    if not networks:
        return np.empty((len(couplings), 0) if many else 0)
    lat = latency(delay)
    T = device.sample_time
    pl, positions, size = _batch_plant(device, networks, lat)
    carrier = _carrier(size // 2, T)
    nb = len(networks)
    if isinstance(environment, str) and environment == "tustin_object":
        environment = DiscreteEnvironment.tustin(
            np.broadcast_to(1.0 if m_o is None else m_o, (nb,)),
            np.broadcast_to(0.0 if b_o is None else b_o, (nb,)),
            np.broadcast_to(0.0 if k_o is None else k_o, (nb,)),
            T,
        )
    discrete = isinstance(environment, DiscreteEnvironment)
    extra = {} if discrete else _env_kwargs(environment, k_wall, m_o, k_o)
    t = None
    out = np.empty((len(couplings), nb))
    for qi, c in enumerate(couplings):
        if discrete:
            L = _discrete_loop(pl, size, c, environment, lat, T, nb)
        else:
            L = loop_matrices(
                carrier,
                "impedance",
                environment,
                c,
                mass=np.zeros(nb),
                damping=np.zeros(nb),
                stiffness=np.zeros(nb),
                delay=lat,
                plant=pl,
                **extra,
            )
        if t is None:
            t = _translation(carrier, environment, lat, positions, size, L.shape[-1])
        out[qi] = loop_radius(L, t)[0]
    return out if many else out[0]


def _translation(carrier, environment, lat, positions, size, m):
    """The state that moves everything by one metre, where the environment lets it (free
    motion, a free object); ``None`` where it is anchored (:func:`loop_radius` checks)."""
    if isinstance(environment, DiscreteEnvironment):
        if environment.translation is None:
            return None
        t = np.zeros(m)
        t[:size] = positions
        t[size] = 1.0  # x_prev
        q = environment.translation.size
        t[size + 2 : size + 2 + q] = environment.translation
        return t
    if not environment.startswith("free"):
        return None
    names = state_names(carrier, "impedance", environment, lat)
    t = np.zeros(m)
    t[:size] = positions
    for i, name in enumerate(names[size:], start=size):
        if name in ("x_prev", "x_e"):
            t[i] = 1.0
    return t


def critical_stiffness(
    device: Device,
    b_c: float,
    networks,
    environment: str = "pinned",
    *,
    grid,
    delay=0.0,
    **env,
) -> np.ndarray:
    """For each network, the smallest ``k_c`` of the increasing ``grid`` (N/m) at which the loop
    with damping ``b_c`` is unstable, refined between the grid's neighbours by interpolating
    ``log r`` in ``log k_c`` (``inf`` where every ``k_c`` of the grid is stable, the first
    grid value where already the first is unstable): ``(len(networks),)``.

    The termination's own lightly damped modes keep its radius just below 1 at every ``k_c``
    (a 10 kg mass on a soft spring: ``1 - 1e-7``), so the radius at one ``k_c`` does not say how
    near a termination is to instability; the stiffness it takes does.
    """
    grid = np.asarray(grid, dtype=float)
    r = radii(
        device,
        [SpringDamperCoupling(float(k), b_c) for k in grid],
        networks,
        environment,
        delay=delay,
        **env,
    )  # (ng, nb)
    r = np.nan_to_num(r, nan=np.inf)
    bad = r >= 1.0 + UNSTABLE_TOL
    first = np.argmax(bad, axis=0)
    out = np.full(r.shape[1], np.inf)
    hit = bad.any(axis=0)
    for i in np.flatnonzero(hit):
        j = first[i]
        if j == 0:
            out[i] = grid[0]
            continue
        lo = np.log(max(r[j - 1, i], 1e-300)) - UNSTABLE_TOL
        hi = np.log(min(r[j, i], 1e300)) - UNSTABLE_TOL
        x0, x1 = np.log(grid[j - 1]), np.log(grid[j])
        f = (0.0 - lo) / (hi - lo) if hi > lo else 1.0
        out[i] = float(np.exp(x0 + min(max(f, 0.0), 1.0) * (x1 - x0)))
    return out
