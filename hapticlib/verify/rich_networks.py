"""Passive mechanical networks at the handle and the plant they make with the chain.

Part of :mod:`hapticlib.verify.rich_terminations` (its docstring tells the whole story). A
:class:`Network` is a termination richer than a grasp: the grasp's mass at the handle, internal
masses, springs and dampers in parallel (a *link*) between any two nodes or a node and ground,
and Maxwell elements (a spring in series with a damper, with the spring's deflection as its
state). Every element is passive, so the network is; its impedance at the handle
(:func:`network_impedance`) is positive real.

The chain and the network form one continuous linear system (:func:`plant`), its states put in
the layout of a "carrier" chain whose last position is the actuator's, so that
:func:`hapticlib.verify.loop.loop_matrices` can close the loop on it; :func:`_batch_plant`
discretizes a batch of them exactly over the sample (or the two parts of a fractional latency's
sample). The chain's own matrices are :mod:`hapticlib.model.chain`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _checks
from ..errors import InputError
from ..model.chain import damping_matrix, mass_matrix, stiffness_matrix
from ..model.device import Device
from ..model.zdomain import zoh
from ..units import quantity

__all__ = ["Network", "network_impedance", "plant"]


@dataclass(frozen=True)
class Network:
    """A passive mechanical network at the handle (module docstring).

    Nodes: ``0`` is ground, ``1`` the handle, ``2 .. len(masses) + 1`` the internal masses.

    Attributes
    ----------
    masses : tuple of float
        The internal nodes' masses, kg (positive).
    links : tuple of (i, j, k, b)
        A spring ``k`` (N/m) and a damper ``b`` (N·s/m) in parallel between nodes ``i`` and ``j``.
    maxwell : tuple of (i, j, k, b)
        A spring ``k`` in series with a damper ``b`` between nodes ``i`` and ``j`` (both > 0).
    handle_mass : float
        Mass moving with the handle, kg (the grasp's ``m_H``).
    """

    masses: tuple = ()
    links: tuple = ()
    maxwell: tuple = ()
    handle_mass: float = 0.0

    def __post_init__(self):
        m = tuple(
            _checks.number(f"masses[{i}]", x, "kg", positive=True)
            for i, x in enumerate(self.masses)
        )
        nodes = len(m) + 2
        out = []
        for kind, items, strict in (("links", self.links, False), ("maxwell", self.maxwell, True)):
            checked = []
            for e, item in enumerate(items):
                if len(item) != 4:
                    raise InputError(f"{kind}[{e}] must be (i, j, k, b), got {item!r}")
                i, j, k, b = item
                for name, node in (("i", i), ("j", j)):
                    if not (isinstance(node, (int, np.integer)) and 0 <= node < nodes):
                        raise InputError(
                            f"{kind}[{e}] node {name} must be a node 0 to {nodes - 1}, got {node!r}"
                        )
                if i == j:
                    raise InputError(f"{kind}[{e}] joins node {i} to itself")
                k = _checks.number(
                    f"{kind}[{e}] k", k, "N/m", nonnegative=not strict, positive=strict
                )
                b = _checks.number(
                    f"{kind}[{e}] b", b, "N·s/m", nonnegative=not strict, positive=strict
                )
                checked.append((int(i), int(j), k, b))
            out.append(tuple(checked))
        object.__setattr__(self, "masses", m)
        object.__setattr__(self, "links", out[0])
        object.__setattr__(self, "maxwell", out[1])
        object.__setattr__(
            self,
            "handle_mass",
            _checks.number("handle_mass", self.handle_mass, "kg", nonnegative=True),
        )

    @classmethod
    def grasp(cls, mass=0.0, damping=0.0, stiffness=0.0) -> Network:
        """The verification's grasp: ``m_H`` at the handle, ``b_H`` and ``k_H`` to ground."""
        return cls((), ((1, 0, stiffness, damping),), (), mass)

    def describe(self) -> str:
        def node(i):
            return {0: "ground", 1: "handle"}.get(i, f"mass {i - 1}")

        def q(v, u):
            return quantity(v, u)

        hm = self.handle_mass
        parts = [f"m_H = {q(hm, 'kg')} at the handle"] if hm else []
        parts += [f"mass {i + 1} = {q(m, 'kg')}" for i, m in enumerate(self.masses)]
        parts += [
            f"{node(i)}-{node(j)}: spring {q(k, 'N/m')} || damper {q(b, 'N·s/m')}"
            for i, j, k, b in self.links
        ]
        parts += [
            f"{node(i)}-{node(j)}: spring {q(k, 'N/m')} in series with damper {q(b, 'N·s/m')}"
            for i, j, k, b in self.maxwell
        ]
        return "; ".join(parts) or "nothing (hands off)"

    def as_dict(self) -> dict:
        return {
            "handle_mass": self.handle_mass,
            "masses": list(self.masses),
            "links": [list(x) for x in self.links],
            "maxwell": [list(x) for x in self.maxwell],
        }


def _free_matrices(net: Network, n_chain_nodes: int, device: Device | None):
    """``M, B, K`` over the position nodes (the chain's, then the internal masses) and the
    Maxwell elements' ``(i, j, k, b)`` in those nodes' indices (``None`` for ground)."""
    M_int = len(net.masses)
    N = n_chain_nodes + M_int
    Mm, Bm, Km = np.zeros((N, N)), np.zeros((N, N)), np.zeros((N, N))
    if device is not None:
        Mm[:n_chain_nodes, :n_chain_nodes] = mass_matrix(device)
        Bm[:n_chain_nodes, :n_chain_nodes] = damping_matrix(device)
        Km[:n_chain_nodes, :n_chain_nodes] = stiffness_matrix(device)
    Mm[0, 0] += net.handle_mass
    for j, m in enumerate(net.masses):
        Mm[n_chain_nodes + j, n_chain_nodes + j] = m

    def idx(node):
        if node == 0:
            return None
        return 0 if node == 1 else n_chain_nodes + node - 2

    for i, j, k, b in net.links:
        a, c = idx(i), idx(j)
        for mat, v in ((Km, k), (Bm, b)):
            for p in (a, c):
                if p is not None:
                    mat[p, p] += v
            if a is not None and c is not None:
                mat[a, c] -= v
                mat[c, a] -= v
    return Mm, Bm, Km, [(idx(i), idx(j), k, b) for i, j, k, b in net.maxwell]


def network_impedance(net: Network, s) -> np.ndarray:
    """The network's impedance at the handle, ``Z(s) = F/v`` (N·s/m): the force the network
    (with the handle's mass ``m_H``) takes to move the handle at velocity ``v``; ``(ns,)``.
    Positive real for every network (the tests check its real part on the imaginary axis)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    Mm, Bm, Km, mx = _free_matrices(net, 1, None)
    N = Mm.shape[0]
    out = np.empty(s.size, dtype=complex)
    for q, sq in enumerate(s):
        D = Mm * sq * sq + Bm * sq + Km  # position per force, nodes
        for i, j, k, b in mx:  # a Maxwell element: a spring k b s/(k + b s) per position
            c = k * b * sq / (k + b * sq)
            for p in (i, j):
                if p is not None:
                    D[p, p] += c
            if i is not None and j is not None:
                D[i, j] -= c
                D[j, i] -= c
        if N == 1:
            Zx = D[0, 0]
        else:  # the internal nodes are free: the handle's dynamic stiffness after eliminating them
            Zx = D[0, 0] - D[0, 1:] @ np.linalg.solve(D[1:, 1:], D[1:, 0])
        out[q] = Zx / sq  # F/x -> F/v
    return out


def _continuous(device: Device, net: Network):
    """``(A, b, layout)`` of the chain with the network: states ``(x, v, s)`` over the position
    nodes (chain, then internal) and the Maxwell deflections; ``b`` the actuator's column
    (``-F_d`` on the last chain mass)."""
    n = device.n
    Mm, Bm, Km, mx = _free_matrices(net, n, device)
    N = Mm.shape[0]
    q = len(mx)
    m = 2 * N + q
    A = np.zeros((m, m))
    minv = 1.0 / np.diag(Mm)
    A[:N, N : 2 * N] = np.eye(N)
    A[N : 2 * N, :N] = -minv[:, None] * Km
    A[N : 2 * N, N : 2 * N] = -minv[:, None] * Bm
    for e, (i, j, k, b) in enumerate(mx):
        col = 2 * N + e
        # ds/dt = v_i - v_j - (k/b) s ; the spring's force k s pulls node i back, node j on
        if i is not None:
            A[col, N + i] += 1.0
            A[N + i, col] -= k * minv[i]
        if j is not None:
            A[col, N + j] -= 1.0
            A[N + j, col] += k * minv[j]
        A[col, col] = -k / b
    bvec = np.zeros(m)
    bvec[N + n - 1] = -minv[n - 1]
    return A, bvec, (n, N, q)


#: The rate of the decoupled padding state (1/s): its eigenvalue exp(-rate T) is far inside.
_PAD_RATE = 1e3


def _carrier_order(n: int, N: int, q: int):
    """The permutation into the carrier's layout (first half ends with the actuator's position)
    and the size: ``(order, size, pad)`` with ``order[c]`` the original state of carrier state
    ``c`` (``-1`` for the padding state)."""
    extra = list(range(2 * N, 2 * N + q))
    pad = q % 2
    if pad:
        extra.append(-1)
    e = len(extra) // 2
    x_int = list(range(n, N))
    x_chain = list(range(n))
    v_chain = [N + i for i in range(n)]
    v_int = [N + i for i in range(n, N)]
    order = extra[:e] + x_int + x_chain + v_chain + v_int + extra[e:]
    return np.array(order), len(order), pad


def plant(device: Device, net: Network):
    """The continuous plant in the carrier's layout: ``(A, b, positions)``; ``positions`` marks
    the absolute positions (for the translation of a free loop)."""
    A, bvec, (n, N, q) = _continuous(device, net)
    order, size, pad = _carrier_order(n, N, q)
    Ac = np.zeros((size, size))
    bc = np.zeros(size)
    real = order >= 0
    idx = order[real]
    Ac[np.ix_(real, real)] = A[np.ix_(idx, idx)]
    bc[real] = bvec[idx]
    Ac[~real, ~real] = -_PAD_RATE
    positions = np.zeros(size, dtype=bool)
    positions[real] = idx < N
    return Ac, bc, positions


def _steps(T: float, lat):
    f = lat.fraction
    return (T,) if f == 0 else ((1.0 - f) * T, f * T)


def _batch_plant(device: Device, networks, lat):
    """The discretized plants of a batch of networks of one structure, as
    :func:`~hapticlib.verify.loop.loop_matrices` takes them: ``(plant, positions, size)``."""
    T = device.sample_time
    mats = [plant(device, net) for net in networks]
    if len({A.shape[0] for A, _, _ in mats}) != 1:
        raise InputError("radii takes networks of one structure (the same number of states)")
    A = np.array([a for a, _, _ in mats])
    b = np.array([x for _, x, _ in mats])
    size = A.shape[1]
    pl = {}
    for h in _steps(T, lat):
        Phi, Gam = zoh(A, b, h)
        G4 = np.zeros((len(networks), size, 4))
        G4[:, :, 0] = Gam
        pl[h] = (Phi, G4)
    return pl, mats[0][2], size
