"""Long chains on the sampled model (issue 35, item 4): the exact hold from the chain's modes in
O(n²) (``hapticlib.model.chain_modes``) against the dense eigendecomposition of the state
matrix (``hapticlib.model.zdomain.zoh_columns``), which short chains keep bit for bit.

The two routes compute the same modal sum ``Σ_k a_k / ((z - 1) - expm1(μ_k T))`` from different
eigenvalues and residues, so they agree to the first-order error of that sum
(:func:`modal_sum_bound`), not to a fixed number of digits."""

import tracemalloc

import numpy as np
import pytest
from helpers import EPS

import hapticlib.model.chain_modes as chain_modes
import hapticlib.model.chain_roots as chain_roots
import hapticlib.model.discretize as discretize
from hapticlib.model.chain import input_matrix, measured_force_row, state_matrix
from hapticlib.model.device import Device, hbfd
from hapticlib.model.discretize import _output_rows, chain_twoport
from hapticlib.model.zdomain import exact_zeros, frequency_grid, zoh_columns


def _random_chain(rng, n, masses, stiffness, damping, ground, T, name, load_cell=1):
    """Masses and springs log-uniform in their ranges, dampers uniform."""
    return Device(
        list(10 ** rng.uniform(*np.log10(masses), n)),
        list(10 ** rng.uniform(*np.log10(stiffness), n - 1)),
        list(rng.uniform(*damping, n - 1)),
        ground,
        T,
        name=name,
        load_cell=load_cell,
    )


def _chains():
    rng = np.random.default_rng(35)
    n = chain_modes.MODES_MIN_MASSES
    return [
        # the benchmark's chain: equal masses, 10 % damping ratio (eq. 28)
        Device.from_damping_ratio([5.0 / 24] * 24, [1e5 * 24] * 23, 0.1, 5.0, 1e-3, name="uniform"),
        _random_chain(rng, n, (0.05, 1.0), (1e3, 1e6), (0.1, 30.0), 4.0, 1e-3, "light", 3),
        _random_chain(rng, 36, (1e-3, 10.0), (1e2, 1e7), (0.0, 300.0), 0.7, 5e-4, "wide", 20),
        # no element damper, a ground damper of 1e-3: modes on the imaginary axis, nearly
        Device([0.1] * 40, [4e6] * 39, [0.0] * 39, 1e-3, 1e-4, name="undamped", load_cell=39),
        # heavy, far from proportional damping: modal damping is a poor start
        _random_chain(rng, 30, (0.05, 1.0), (1e3, 1e6), (0.0, 300.0), 400.0, 1e-3, "heavy", 7),
    ]


CHAINS = _chains()


def dense_modes(device):
    """The dense route's eigendecomposition of the state matrix (unit columns, exact zeros)."""
    A = state_matrix(device)
    mu, V = exact_zeros(A, *np.linalg.eig(A))
    return A, mu, V


def modal_sum_bound(device, w, rows):
    """First-order error of the dense route's modal sum of the outputs ``rows`` (over the states),
    ``(nout, nw)``: each term ``a_k / d_k`` (``a_k = (C V)_k (V^{-1} b)_k φ_k``, ``d_k = (z - 1) -
    expm1(μ_k T)``) moves with its residue, known to ``eps cond(V)`` relative, and with its
    eigenvalue, known to ``eps |A| κ_k`` (``κ_k`` the row norm of ``V^{-1}``: the eigenvalue's
    condition number with unit eigenvectors), through ``φ_k`` and ``d_k``. The two routes differ
    by less than ``2n`` times this (the dimension's factor of a rounding bound; up to 55x seen on
    random chains of 16 to 160 masses, 0.03x on these)."""
    T = device.sample_time
    A, mu, V = dense_modes(device)
    b = input_matrix(device)[:, 1]
    Vi = np.linalg.inv(V)
    kappa = np.linalg.norm(Vi, axis=1)  # the columns of V are unit vectors
    cond = np.linalg.cond(V)
    muT = mu * T
    em1 = np.expm1(muT)
    small = np.abs(muT) < 1e-12
    phi = np.where(small, T, em1 / np.where(small, 1.0, mu))
    dphi = np.where(small, T * T / 2, (T * (em1 + 1) - phi) / np.where(small, 1.0, mu))  # φ'
    theta = w * T
    zm1 = 2j * np.sin(0.5 * theta) * np.exp(0.5j * theta)
    d = np.abs(zm1[None, :] - em1[:, None])
    a = (np.abs(rows) @ np.abs(V)) * np.abs((Vi @ b) * phi)
    dmu = kappa * np.linalg.norm(A, 2)
    per_term = cond + dmu[:, None] * (
        np.abs(dphi / phi)[:, None] + T * np.abs(em1 + 1)[:, None] / d
    )
    return EPS * (a @ (per_term / d))


def _rows(device, e):
    return _output_rows(device, *measured_force_row(device, e, 1.0))


@pytest.mark.parametrize("device", CHAINS, ids=lambda d: d.name)
def test_the_modes_give_the_dense_routes_exact_hold(device):
    T, e = device.sample_time, device.load_cell - 1
    w = frequency_grid(T, 1.0, 400)
    G = chain_modes.chain_zoh_columns(device, w, e, 1.0)
    assert G is not None  # the modes passed their checks
    rows = _rows(device, e)
    ref = zoh_columns(state_matrix(device), input_matrix(device)[:, 1], rows, T, w)
    bound = 2 * device.n * modal_sum_bound(device, w, rows)
    assert np.all(np.abs(G - ref) <= bound)


@pytest.mark.parametrize("element", [0, 11, 22])
def test_every_load_cell_reads_alike(element):
    device = CHAINS[0]
    T = device.sample_time
    w = frequency_grid(T, 1.0, 200)
    G = chain_modes.chain_zoh_columns(device, w, element, -1.0)
    rows = _output_rows(device, *measured_force_row(device, element, -1.0))
    ref = zoh_columns(state_matrix(device), input_matrix(device)[:, 1], rows, T, w)
    assert np.all(np.abs(G - ref) <= 2 * device.n * modal_sum_bound(device, w, rows))


@pytest.mark.parametrize("device", CHAINS, ids=lambda d: d.name)
def test_the_eigenvalues_are_the_state_matrixs(device):
    lam = chain_modes.chain_eigenvalues(device)
    A, mu, V = dense_modes(device)
    assert lam[0] == 0  # the translation, exact by construction
    dist = np.abs(lam[:, None] - mu[None, :])
    nearest = dist.argmin(axis=1)
    assert len(set(nearest.tolist())) == lam.size  # one root for each eigenvalue
    # a simple eigenvalue is known to eps |A| kappa (tests/README.md), the dense one too
    kappa = np.linalg.norm(np.linalg.inv(V), axis=1)
    tol = 2 * lam.size * EPS * np.linalg.norm(A, 2) * kappa[nearest]
    assert np.all(dist[np.arange(lam.size), nearest] <= tol)


def test_gauss_seidel_sweeps_alone_find_the_same_roots(monkeypatch):
    """The Jacobi sweeps hand over to root-at-a-time sweeps; from the start, these find every
    root too (to their convergence, ``_STALL`` relative at most)."""
    device = CHAINS[1]
    lam = chain_modes.chain_eigenvalues(device)
    monkeypatch.setattr(chain_roots, "_JACOBI_SWEEPS", 0)
    seidel = chain_modes.chain_eigenvalues(device)
    dist = np.abs(seidel[:, None] - lam[None, :])
    nearest = dist.argmin(axis=1)
    assert len(set(nearest.tolist())) == lam.size
    assert np.all(dist.min(axis=1) <= 4 * chain_modes._STALL * np.abs(lam[nearest]))


@pytest.mark.parametrize("device", CHAINS, ids=lambda d: d.name)
def test_the_condition_bounds_the_dense_routes(device):
    """The modes' Frobenius condition is never below the dense route's 2-norm condition of the
    same (unit-column) eigenvector matrix, so that its bound of 1e8 refuses at least what the
    dense route refuses."""
    modes = chain_modes.chain_modes(device)
    _, _, V = dense_modes(device)
    cond2 = np.linalg.cond(V)
    # each known to about n eps cond relative
    assert modes.cond >= cond2 * (1 - 64 * device.n * EPS * cond2)


def _dense_sampled(monkeypatch, device, w, **kw):
    with monkeypatch.context() as m:
        m.setattr(discretize, "MODES_MIN_MASSES", 10**9)
        return chain_twoport(device, w, model="sampled", **kw)


@pytest.mark.parametrize("device", CHAINS[:2], ids=lambda d: d.name)
def test_a_long_chains_sampled_twoport_takes_its_modes(monkeypatch, device):
    T, e = device.sample_time, device.load_cell - 1
    w = frequency_grid(T, 1.0, 300)
    Y, Fm = chain_twoport(device, w, model="sampled")
    Yd, Fmd = _dense_sampled(monkeypatch, device, w)
    # the columns of F_h and eq. (2)'s recursion are the same code on the same numbers: exact
    np.testing.assert_array_equal(Y[:, :, 0], Yd[:, :, 0])
    np.testing.assert_array_equal(Fm[:, 0], Fmd[:, 0])
    rows = _rows(device, e)
    bound = 2 * device.n * modal_sum_bound(device, w, rows)
    bd = np.abs(discretize.backward_difference(w, T))
    assert np.all(np.abs(Y[:, 0, 1] - Yd[:, 0, 1]) <= bound[0])
    assert np.all(np.abs(Y[:, 1, 1] - Yd[:, 1, 1]) <= bd * bound[1])  # -v_d = -(z-1)/(Tz) x_d
    assert np.all(np.abs(Fm[:, 1] - Fmd[:, 1]) <= bound[2])
    Y2 = chain_twoport(device, w, model="sampled", measured_force=False)[0]
    # the same modes without the load cell's row: a product of another shape, its rounding
    assert np.all(np.abs(Y2[:, 0, 1] - Y[:, 0, 1]) <= bound[0])
    assert np.all(np.abs(Y2[:, 1, 1] - Y[:, 1, 1]) <= bd * bound[1])


@pytest.mark.parametrize(
    "device",
    [hbfd(), Device([0.3] * 15, [2e5] * 14, [5.0] * 14, 3.0, 1e-3, name="15 masses")],
    ids=lambda d: d.name,
)
def test_a_short_chain_keeps_the_dense_route_bit_for_bit(monkeypatch, device):
    """The book's devices (1 to 8 masses) keep the results their data were computed with."""
    assert device.n < chain_modes.MODES_MIN_MASSES
    T, e = device.sample_time, device.load_cell - 1
    w = frequency_grid(T, 1.0, 300)

    def spy(*args, **kwargs):
        raise AssertionError("a short chain took its modes")

    monkeypatch.setattr(discretize, "chain_zoh_columns", spy)
    Y, Fm = chain_twoport(device, w, model="sampled")
    G = zoh_columns(state_matrix(device), input_matrix(device)[:, 1], _rows(device, e), T, w)
    # the same function on the same numbers: exact
    np.testing.assert_array_equal(Y[:, 0, 1], G[0])
    np.testing.assert_array_equal(Y[:, 1, 1], -discretize.backward_difference(w, T) * G[1])
    np.testing.assert_array_equal(Fm[:, 1], G[2])


def test_a_chain_without_a_ground_damper_takes_the_dense_route(monkeypatch):
    """A free chain has a double eigenvalue at 0 (defective): the modes decline it, and the dense
    route solves it directly, as for a short chain."""
    n = chain_modes.MODES_MIN_MASSES
    free = Device([0.2] * n, [1e5] * (n - 1), [2.0] * (n - 1), 0.0, 1e-3, name="free")
    w = frequency_grid(free.sample_time, 1.0, 100)
    assert chain_modes.chain_zoh_columns(free, w, 0, 1.0) is None
    Y, Fm = chain_twoport(free, w, model="sampled")
    Yd, Fmd = _dense_sampled(monkeypatch, free, w)
    np.testing.assert_array_equal(Y, Yd)  # the same route: exact
    np.testing.assert_array_equal(Fm, Fmd)


def test_no_temporary_grows_as_masses_times_points():
    """256 masses on 10^4 points: the dense route's ``2n x points`` complex temporaries were 82 MB
    each; the modes' route holds a few ``n x 2n`` arrays and one block of the sum (11 MB seen)."""
    n, points = 256, 10_000
    device = Device.from_damping_ratio([5.0 / n] * n, [1e5 * n] * (n - 1), 0.1, 5.0, 1e-3)
    w = frequency_grid(device.sample_time, 1.0, points)
    tracemalloc.start()
    try:
        G = chain_modes.chain_zoh_columns(device, w, 0, 1.0)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert G is not None and G.shape == (3, points)
    assert peak < 2 * n * points * 16 / 4  # a quarter of one 2n x points complex array
