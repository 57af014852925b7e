"""Designs and reports with their checks (hapticlib.verify.checked): the exact design, the bounds on
the two discrete models, Llewellyn's precondition, the verification and passivity, checked
against closed forms from the literature (Colgate & Schenkel 1997; Gil et al. 2004; Diolaiti
et al. 2006), python-control's discretizations of an independent model (``helpers``) and the
search itself."""

import control
import numpy as np
import pytest
from helpers import critical_stiffness_ref, freq_resp, log_boundary, state_space, zoh_spring_radius

from hapticlib import paper
from hapticlib.design.admittance import mc_bound
from hapticlib.design.couplings import MassDamperCoupling, PDController, SpringDamperCoupling
from hapticlib.design.impedance import kc_bound
from hapticlib.model.device import Device, hbfd
from hapticlib.model.measured import synthesize
from hapticlib.model.statespace import from_chain
from hapticlib.model.zdomain import backward_difference
from hapticlib.verify import checked, search
from hapticlib.verify.loop import Latency, loop_matrices, loop_radius, translation
from hapticlib.verify.search import Family, verify

T = 1e-3
PD = PDController(paper.KP.value, paper.KD.value)
#: The textbook sampled wall: one mass m = 0.1 kg with a damper b = 0.5 N*s/m to ground, 1 ms.
M1, B1 = 0.1, 0.5
ONE = Device([M1], [], [], B1, T, name="one mass")
#: For the checks that do not look at the verification: one termination, hands off.
HANDS_OFF = Family(
    mass=(0.0,), damping=(0.0,), stiffness=(0.0,), environments=("pinned",), starts=0
)


@pytest.fixture(scope="module")
def exact_hbfd():
    """The exact design of the HBFD at b_c = 100 N*s/m (section VI's damping), no latency."""
    return checked.impedance_design(hbfd(), paper.BC1.value)


def test_the_exact_design_is_verified_and_at_its_boundary(exact_hbfd):
    """The stiffest k_c the exact loop verifies, found by bisection to 0.5 % and rounded down to
    3 digits: verified, and 2 % stiffer is unstable."""
    r = exact_hbfd
    assert (r.display, r.model, r.digits) == ("impedance", "exact", 3) and r.holds()
    assert r.verified is True and r.verification.worst_radius < 1 and r.precondition.holds
    assert (
        r.value == r.coupling.k_c and r.coupling.b_c == 100.0 and float(f"{r.value:.3g}") == r.value
    )
    assert not verify(hbfd(), "impedance", SpringDamperCoupling(1.02 * r.value, 100.0)).stable
    # below eq. (2)'s 117 kN/m (section VI), which the exact loop does not verify (test_search.py)
    eq2 = kc_bound(hbfd(), 100.0)
    assert paper.KC1.accepts(eq2.kc_max) and r.value < 0.9 * eq2.kc_max


def test_the_exact_admittance_design_is_the_loops_boundary():
    """Against one termination (a stiff grasp in free motion, where section VI's couplings fail)
    the exact design is the smallest m_c along b_c = 50 m_c whose loop is stable, found here by
    bisection on the loop's spectral radius, rounded up to 3 digits."""
    grasp = dict(mass=2.0, damping=60.0, stiffness=1e5)
    one = Family(
        mass=(grasp["mass"],),
        damping=(grasp["damping"],),
        stiffness=(grasp["stiffness"],),
        environments=("free_penalty",),
        starts=0,
    )
    r = checked.admittance_design(hbfd(), PD, 50.0, family=one)
    t = translation(hbfd(), "admittance", "free_penalty")

    def inverse_radius(m):  # heavier is more stable: 1/r crosses 1 upward
        A = loop_matrices(
            hbfd(),
            "admittance",
            "free_penalty",
            MassDamperCoupling(m, 50.0 * m),
            controller=PD,
            **grasp,
        )
        return 1.0 / loop_radius(A[0], t)[0]

    edge = log_boundary(inverse_radius, 0.1, 1e3)
    assert r.model == "exact" and r.verified is True and r.digits == 3
    assert (
        edge
        <= r.value
        <= edge * (1 + 2 * checked.EXACT_RTOL) + 10 ** (np.floor(np.log10(edge)) - 2)
    )
    assert r.coupling == MassDamperCoupling(r.value, 50.0 * r.value)


# --- the textbook one-mass wall ----------------------------------------------------------------


def eq9_largest_kc(Y, w, b_c=0.0):
    """The largest k_c of eq. (9) on a two-port ``Y`` (computed here from its definition): at each
    frequency ``Re 1/Z_c >= (|Y12 Y21| + Re Y12 Y21)/(2 Re Y11) - Re Y22``,
    ``Z_c = b_c + k_c T z/(z-1)``,
    by bisection on ``k_c``."""
    p = Y[:, 0, 1] * Y[:, 1, 0]
    L = (np.abs(p) + p.real) / (2 * Y[:, 0, 0].real) - Y[:, 1, 1].real
    z = np.exp(1j * w * T)

    def ok(k):
        return np.all((1.0 / (b_c + k * T * z / (z - 1))).real >= L)

    lo, hi = 1e-3, 1e9
    for _ in range(60):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def one_mass_twoport(w, model):
    """The one-mass device's discrete two-port from python-control: eq. (2) (Tustin columns, the
    actuator's through Y(s)/s and the backward difference), or the sampled model (the actuator
    column by the exact hold of c2d, the measured velocity a first difference)."""
    bd = backward_difference(w, T)
    vel = freq_resp(control.c2d(state_space(ONE, ["v_h", "-v_d"]), T, "tustin"), w, T)
    pos_t = freq_resp(control.c2d(state_space(ONE, ["x_h", "-x_d"]), T, "tustin"), w, T)
    Y = np.empty((w.size, 2, 2), dtype=complex)
    Y[:, 0, 0] = vel[:, 0, 0]
    if model == "eq2":
        Y[:, 1, 0] = vel[:, 1, 0]
        Y[:, :, 1] = pos_t[:, :, 1] * bd[:, None]
    else:
        zoh = freq_resp(control.c2d(state_space(ONE, ["v_h", "-x_d"]), T, "zoh"), w, T)
        Y[:, 1, 0] = bd * pos_t[:, 1, 0]
        Y[:, 0, 1] = zoh[:, 0, 1]
        Y[:, 1, 1] = bd * zoh[:, 1, 1]
    return Y


@pytest.fixture(scope="module")
def one_mass_designs():
    return {m: checked.impedance_design(ONE, 0.0, model=m) for m in ("eq2", "sampled", "exact")}


def test_the_textbook_wall_on_eq2_is_4000_and_unstable(one_mass_designs):
    """Eq. (9) on eq. (2)'s model of the one-mass wall allows 4000 N/m, four times what a
    sampled spring on it can hold (Gil et al. 2004): the exact loop is unstable there, and the
    design is flagged."""
    r = one_mass_designs["eq2"]
    w = ONE.grid(1.0, 1000)
    assert kc_bound(ONE, 0.0, n=1000).kc_max == pytest.approx(
        eq9_largest_kc(one_mass_twoport(w, "eq2"), w), rel=1e-6
    )
    assert r.value == pytest.approx(4000.0, rel=1e-3)
    assert zoh_spring_radius(M1, B1, r.value, T) > 1  # hands off, pinned: already unstable
    assert r.verified is False and not r.holds() and r.verification.environment == "pinned"


@pytest.mark.parametrize("model", ["sampled", "exact"])
def test_the_textbook_wall_on_the_sampled_model_and_the_exact_loop_is_2b_over_T(
    one_mass_designs, model
):
    """The sampled model's bound and the exact loop both give Colgate & Schenkel's 2 b / T =
    1000 N/m (the small-bT/m limit of Gil et al.'s critical stiffness, Diolaiti et al. 2006),
    and both are verified."""
    r = one_mass_designs[model]
    assert r.value == pytest.approx(2 * B1 / T, rel=5e-3)
    assert r.verified is True and r.holds()
    # the exact design is bounded by the family's heaviest hand (10 kg) on a pinned object
    assert r.value <= critical_stiffness_ref(M1 + 10.0, B1, T)
    if model == "sampled":
        w = ONE.grid(1.0, 1000)
        assert kc_bound(ONE, 0.0, n=1000, model="sampled").kc_max == pytest.approx(
            eq9_largest_kc(one_mass_twoport(w, "sampled"), w), rel=1e-6
        )


@pytest.mark.parametrize("b_c", [0.0, 0.1, 0.3])
def test_the_passivity_closed_form_flips_at_2_b_minus_bc_over_T(b_c):
    """Colgate & Schenkel (1997): the one-mass wall is passive iff b > k_c T/2 + b_c."""
    edge = 2 * (B1 - b_c) / T
    below = checked.impedance_check(
        ONE, SpringDamperCoupling(0.99 * edge, b_c), family=HANDS_OFF
    ).passivity
    above = checked.impedance_check(
        ONE, SpringDamperCoupling(1.01 * edge, b_c), family=HANDS_OFF
    ).passivity
    assert below.closed_form is True and above.closed_form is False
    assert (
        checked.impedance_check(
            hbfd(), SpringDamperCoupling(5e4, 100.0), n=200, family=HANDS_OFF
        ).passivity.closed_form
        is None
    )


def hermitian_passive(P):
    """Every frequency's Hermitian part positive semi-definite (numpy's eigenvalues)."""
    H = 0.5 * (P + np.conj(np.swapaxes(P, -1, -2)))
    lam = np.linalg.eigvalsh(H)
    return bool(np.all(lam[:, 0] >= -1e-12 * np.abs(lam).max(axis=1)))


@pytest.mark.parametrize("k_c", [50e3, 117e3])
def test_two_port_passivity_on_the_sampled_model(k_c):
    """``passive``: the interface of eq. (7) on the sampled model (python-control's ZOH of the
    independent model) has a positive semi-definite Hermitian part at every grid frequency."""
    d = hbfd()
    rep = checked.impedance_check(d, SpringDamperCoupling(k_c, 100.0), n=2000, family=HANDS_OFF)
    w = d.grid(1.0, 2000)
    bd = backward_difference(w, T)
    tus = freq_resp(control.c2d(state_space(d, ["v_h", "-x_d"]), T, "tustin"), w, T)
    zoh = freq_resp(control.c2d(state_space(d, ["v_h", "-x_d"]), T, "zoh"), w, T)
    Y = np.stack(
        [
            np.stack([tus[:, 0, 0], zoh[:, 0, 1]], -1),
            np.stack([bd * tus[:, 1, 0], bd * zoh[:, 1, 1]], -1),
        ],
        1,
    )
    z = np.exp(1j * w * T)
    Y[:, 1, 1] += 1.0 / (100.0 + k_c * T * z / (z - 1))
    assert rep.passivity.passive is hermitian_passive(Y)
    assert rep.passivity.passive is (k_c == 50e3)


# --- the bounds' designs: convergence and the grid --------------------------------------------


def test_the_sampled_admittance_design_binds_at_the_grids_edge():
    """On the sampled model the bound of eq. (21) binds at the lowest frequency of a grid from
    1 rad/s: not converged (a lower wmin asks for more), certified only from 1 rad/s."""
    r = mc_bound(hbfd(), PD, 50.0, model="sampled")
    assert r.converged is False and r.w_bind == r.certified_from == 1.0 == r.wmin
    lower = mc_bound(hbfd(), PD, 50.0, wmin=0.5, model="sampled")
    assert lower.mc_min > 2 * r.mc_min and lower.certified_from == 0.5
    # eq. (2)'s binds inside the grid (at about 150 rad/s): converged, the same from a lower wmin
    e = mc_bound(hbfd(), PD, 50.0)
    assert e.converged is True and 100 < e.w_bind < 200 and e.certified_from == 1.0
    assert mc_bound(hbfd(), PD, 50.0, wmin=0.5).mc_min == pytest.approx(e.mc_min, rel=1e-6)
    c = checked.admittance_design(hbfd(), PD, 50.0, model="sampled")
    assert (
        c.bound.converged is False
        and c.value == pytest.approx(r.mc_min, rel=1e-3)
        and c.value >= r.mc_min
    )


def test_the_impedance_design_binds_inside_its_grid():
    r = kc_bound(hbfd(), 100.0)
    assert r.converged is True and r.certified_from == 1.0 and 50 < r.w_bind < 120
    assert kc_bound(hbfd(), 100.0, wmin=0.5).kc_max == pytest.approx(r.kc_max, rel=1e-6)


# --- the checks -----------------------------------------------------------------------------


def test_a_position_loop_too_stiff_fails_the_precondition():
    r = checked.admittance_check(
        hbfd(), PDController(5e6, 100.0), MassDamperCoupling(31.0, 1550.0), n=500, family=HANDS_OFF
    )
    assert r.precondition.holds is False and r.precondition.max_pole > 1 and not r.holds()
    ok = checked.admittance_check(hbfd(), PD, MassDamperCoupling(60.0, 3000.0), n=500)
    assert ok.precondition.holds is True and ok.verified is True and ok.holds()


def test_no_coupling_says_where_one_exists():
    """No k_c works with a b_c above 1/max L (eq. 9 on the sampled model): the hint's number is
    that boundary."""
    r = checked.impedance_design(hbfd(), 1e4, model="sampled")
    assert r.coupling is None and not r.feasible and not r.holds() and r.verification is None
    edge = float(r.hint.split("b_c below ")[1].split(" N·s/m")[0])
    assert checked.impedance_design(hbfd(), 0.99 * edge, model="sampled").coupling is not None
    assert checked.impedance_design(hbfd(), 1.01 * edge, model="sampled").coupling is None


def test_designs_on_devices_without_a_chain_are_not_verified():
    ss, meas = from_chain(hbfd()), synthesize(hbfd(), hbfd().grid(1.0, 500))
    r = checked.impedance_design(ss, 100.0, model="sampled", n=500)
    assert r.verification is None and r.verified is None and r.holds() and r.precondition.holds
    m = checked.impedance_design(meas, 100.0, model="eq2", n=500)
    assert m.verification is None and m.precondition.holds is None and m.holds()
    for device in (ss, meas):
        with pytest.raises(ValueError, match="needs a lumped-mass chain"):
            checked.impedance_design(device, 100.0)


def test_the_latency_reaches_the_verification():
    r = checked.impedance_design(ONE, 0.0, model="sampled", delay=Latency(actuator=1.0))
    assert r.delay == Latency(actuator=1.0) and r.verification.delay == Latency(actuator=1.0)
    # the bound on the two-port with the sample of delay (not 2b/T = 1000 N/m without it) is
    # below the one-mass critical stiffness with it (Gil et al. 2004), and verified
    assert r.value < critical_stiffness_ref(M1, B1, T, delay=True) and r.verified is True
    assert r.claim == "guaranteed" and r.value == r.guarantee.value


def test_a_bad_grid_is_refused_before_the_exact_bisection(monkeypatch):
    def verify_spy(*args, **kwargs):
        raise AssertionError("the exact loop was searched for a design whose grid is refused")

    monkeypatch.setattr(checked, "verify", verify_spy)
    monkeypatch.setattr(search, "verify", verify_spy)
    with pytest.raises(ValueError, match="Nyquist"):
        checked.admittance_design(hbfd(), PD, 50.0, wmin=4000.0)


def test_the_exact_design_does_not_depend_on_the_grid():
    """The exact loop has no frequency grid: its largest k_c is the same from any wmin (here
    against a pinned object, hands off, which makes each verification one loop)."""
    ref = checked.impedance_design(hbfd(), 100.0, family=HANDS_OFF)
    low = checked.impedance_design(hbfd(), 100.0, wmin=1e-6, family=HANDS_OFF)
    assert low.value == pytest.approx(ref.value, rel=2 * checked.EXACT_RTOL)
