"""The core check at its edges (issue 36, "Reliability, round three"): a verdict right at every
gain from 0 up, a precision guard that holds however low the grid goes, a state-space device's
sample time in the chain's range, the sampled-model design with the latency, size limits before
any work, and hints that name the latency."""

from __future__ import annotations

import re

import numpy as np
import pytest

from hapticlib.design.couplings import PDController, SpringDamperCoupling
from hapticlib.design.impedance import kc_bound
from hapticlib.design.zwidth import impedance_report
from hapticlib.errors import InputError, PrecisionError
from hapticlib.model.device import Device, hbfd
from hapticlib.model.measured import MeasuredDevice
from hapticlib.model.statespace import StateSpaceDevice, from_chain
from hapticlib.model.twoport import ENTRY_RTOL
from hapticlib.verify import checked, problems
from hapticlib.verify.guarantee import impedance_guarantee
from hapticlib.verify.loop import Latency, loop_matrices, loop_radius, translation, translations
from hapticlib.verify.search import DEFAULT_FAMILY, Family, verify

EPS = np.finfo(float).eps
#: The gains of the issue, N/m: from none through the weak couplings whose slow mode sits
#: within rounding of z = 1 (k_c T/b_c per sample: 1e-17 to 1e-8) to ordinary ones.
GAINS = (0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, 1.0)
DAMPERS = (0.0, 1.0, 100.0)
#: Hands off against each environment the coupling anchors: the slow mode's home.
HANDS_OFF = Family(
    mass=(0.0,),
    damping=(0.0,),
    stiffness=(0.0,),
    walls=(1e4,),
    objects=((1.0, 10.0),),
    environments=("pinned", "wall", "object"),
    starts=0,
)
PD = PDController(1e4, 10.0)


# --- 1. a slow mode near z = 1 is not a drift ----------------------------------------------


@pytest.mark.parametrize("b_c", DAMPERS)
@pytest.mark.parametrize("k_c", GAINS)
def test_a_weak_coupling_is_stable_at_every_gain(k_c, b_c):
    """Hands off, the coupling anchors the device only through its deflection: the translation
    is an exact fixed point of the map (removed), and the slow mode 1 - k_c T/(b_c + b) a simple
    eigenvalue inside the circle. Before, k_c from 1e-9 to 1e-3 read as a drift (radius inf)."""
    if k_c == 0 and b_c == 0:
        pytest.skip("no coupling at all (refused by SpringDamperCoupling)")
    v = verify(hbfd(), "impedance", SpringDamperCoupling(k_c, b_c), family=HANDS_OFF)
    assert v.stable and v.worst_radius < 1.0


@pytest.mark.parametrize("k_c", GAINS[1:])
def test_the_translation_is_kept_where_no_grasp_spring_anchors_it(k_c):
    d, c = hbfd(), SpringDamperCoupling(k_c, 100.0)
    for env, kw in (("pinned", {}), ("wall", {"k_wall": 1e4}), ("object", {"m_e": 1.0, "k_o": 0})):
        A = loop_matrices(d, "impedance", env, c, **kw)[0]
        t = translation(d, "impedance", env)
        # A t = t to the rounding of the product: 64 m eps |A| |t|
        assert np.all(np.abs(A @ t - t) <= 64 * A.shape[0] * EPS * (np.abs(A) @ np.abs(t)))
        r, n = loop_radius(A, translations(d, "impedance", env))
        assert r < 1.0 and n >= 1
        held = loop_matrices(d, "impedance", env, c, stiffness=100.0, **kw)[0]  # a grasp spring
        assert np.abs(held @ t - t).max() > 1e-6  # the device's translation is anchored
        assert loop_radius(held, translations(d, "impedance", env))[0] < 1.0  # (a free object's
        # own translation, k_o = 0, is still kept and removed)


@pytest.mark.parametrize("k_c", GAINS)
def test_the_pinned_loops_radius_at_every_gain(k_c):
    from hapticlib.verify.exact import pinned_loop_radius

    assert pinned_loop_radius(hbfd(), k_c, 100.0) < 1.0


def test_a_drift_still_counts():
    """A Jordan block at 1 stays a drift, with or without a translation to remove."""
    J = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]])
    assert loop_radius(J)[0] == np.inf
    assert loop_radius(J, np.array([0.0, 0.0, 1.0]))[0] == np.inf  # not kept: not removed


def test_the_exact_designs_fallback_sees_a_vanishing_coupling_stable():
    """The exact design falls back on k_c = 1e-9 N/m where its bisection finds no stable k_c:
    the default family finds it stable (it read 'no coupling' before)."""
    v = verify(hbfd(), "impedance", SpringDamperCoupling(1e-9, 100.0), family=DEFAULT_FAMILY)
    assert v.stable and v.worst_radius < 1.0


def test_verify_on_the_command_line_at_a_weak_gain(capsys):
    from hapticlib.cli import main

    status = main(["verify", "impedance", "data/devices/hbfd.toml", "--kc", "1e-6", "--bc", "100"])
    out = capsys.readouterr().out
    assert status == 0 and "UNSTABLE" not in out and "inf" not in out


# --- 2. the precision guard at every wmin ------------------------------------------------


def test_the_sampled_two_port_keeps_its_digits_at_low_frequency():
    """The translation's eigenvalue is 0 exactly, not the solver's 1e-10 /s: the actuator column
    tends to its continuous limit (imaginary parts of order w m/b^2 = 0.2 w), where it carried
    an error of 2e-11/w (0.018 at 1e-9 rad/s, beyond the entries' assumed accuracy)."""
    d = hbfd()
    w = np.geomspace(1e-9, 1e-4, 11)  # (w m/b)^2 <= 1e-8: the real parts are 1/b = 0.2
    Y = d.twoport(w, measured_force=False, model="sampled")[0]
    for i, j in ((0, 1), (1, 1)):
        assert np.all(np.abs(Y[:, i, j].imag) <= w)
        np.testing.assert_allclose(Y[:, i, j].real, (-1) ** (i + 1) * 0.2, rtol=1e-6)


def test_a_state_space_devices_two_port_keeps_its_digits_at_low_frequency():
    """The same chain as a state-space model: its Tustin column solved with sI - A near s = 0 had
    eps |A|/|s| of error (0.027 relative at 1e-9 rad/s); with the translation set apart it is
    the chain's to the entries' rounding, and its design at 1e-9 rad/s is refused alike."""
    w = np.geomspace(1e-9, 1.0, 10)
    Y = from_chain(hbfd()).twoport(w, measured_force=False, model="sampled")[0]
    ref = hbfd().twoport(w, measured_force=False, model="sampled")[0]
    assert np.all(np.abs(Y - ref) <= 1e3 * ENTRY_RTOL * np.abs(ref).max(axis=(1, 2))[:, None, None])
    with pytest.raises(PrecisionError, match="too low"):
        kc_bound(from_chain(hbfd()), 100.0, wmin=1e-9, model="sampled")


@pytest.mark.parametrize("wmin", [1e-3, 1e-5, 1e-7, 1e-9, 1e-12])
def test_the_precision_guard_refuses_every_low_grid(wmin):
    """Below about 0.04 rad/s the bound of eq. (9) cancels on HBFD: refused from 1e-3 down (it
    printed 4.94306e-07 N/m 'to 6 digits' from 1e-9 rad/s before)."""
    with pytest.raises(PrecisionError, match="too low"):
        kc_bound(hbfd(), 100.0, wmin=wmin, model="sampled")
    g = impedance_guarantee(hbfd(), 100.0, wmin=wmin)
    assert g.value is None and "not resolved" in g.reason


def test_the_zwidth_verdict_does_not_depend_on_how_low_the_grid_goes():
    c = SpringDamperCoupling(50_000.0, 100.0)
    reps = [impedance_report(hbfd(), c, wmin, 10_000, model="sampled") for wmin in (1e-3, 1e-9)]
    assert reps[0].unconditionally_stable == reps[1].unconditionally_stable is True


@pytest.mark.parametrize("wmin", [3141.59, 3141.0])
def test_a_grid_at_nyquist_is_refused(wmin):
    """pi/T = 3141.59265 rad/s: within 1e-3/T of it Tustin's tan(wT/2) has lost ENTRY_RTOL."""
    assert EPS / 1e-3 <= ENTRY_RTOL
    for model in ("eq2", "sampled"):
        with pytest.raises(InputError, match="Nyquist"):
            kc_bound(hbfd(), 100.0, wmin=wmin, model=model)
    kc_bound(hbfd(), 100.0, wmin=3000.0)  # a short grid below it is still a grid


# --- 3. a state-space or measured device's sample time -----------------------------------


@pytest.mark.parametrize("T", [1e-12, 1e-7, 0.5])
def test_a_device_without_a_chain_has_the_chains_sample_times(T):
    ss = from_chain(hbfd())
    with pytest.raises(InputError, match=r"sample_time of a state-space device must be from"):
        StateSpaceDevice(ss.A, ss.B, ss.C, ss.D, T)
    w = np.array([1.0, 2.0])
    with pytest.raises(InputError, match=r"sample_time of a measured device must be from"):
        MeasuredDevice(w, np.tile(np.eye(2) * 0.1, (2, 1, 1)), None, T)
    assert StateSpaceDevice(ss.A, ss.B, ss.C, ss.D, 1e-4).sample_time == 1e-4


# --- 4. the sampled-model design with the latency ----------------------------------------


def test_the_sampled_design_includes_the_latency_and_holds_in_the_exact_loop():
    """k_c was 50 042 N/m for every delay; now it is the guarantee with the delay, falls with
    it, and the exact loop with that delay finds it stable against the default family."""
    values = []
    for N in (0, 1, 2, 3):
        r = checked.impedance_design(hbfd(), 100.0, model="sampled", delay=float(N))
        assert r.claim == "guaranteed" and r.value == r.guarantee.value
        assert r.verification.delay == Latency(actuator=float(N)) and r.verified is True
        values.append(r.value)
    assert all(a > b for a, b in zip(values, values[1:], strict=False))


def test_the_sampled_admittance_design_includes_the_latency():
    r0 = checked.admittance_design(hbfd(), PD, 50.0, model="sampled")
    r1 = checked.admittance_design(hbfd(), PD, 50.0, model="sampled", delay=1.0)
    assert r1.value > r0.value and r1.value == r1.guarantee.value and r1.verified is True
    r2 = checked.admittance_design(hbfd(), PD, 50.0, model="sampled", delay=2.0)
    assert r2.coupling is None and r2.precondition.holds is False
    assert "latency 2 samples at the actuator" in r2.hint and "position loop" in r2.hint


# --- 8. size before work; the latency's hint; messages ----------------------------------


def test_a_long_chain_is_refused_before_its_poles(monkeypatch):
    def spy(*args, **kwargs):
        raise AssertionError("the poles of a chain the exact loop refuses were computed")

    monkeypatch.setattr(Device, "poles", spy)
    monkeypatch.setattr(problems, "display_poles", spy)
    long = Device([0.1] * 512, [1e5] * 511, [1.0] * 511, 5.0, 1e-3)
    with pytest.raises(InputError, match="at most 32 masses"):
        checked.impedance_design(long, 10.0)
    with pytest.raises(InputError, match="at most 32 masses"):
        checked.admittance_design(long, PD, 50.0)


def _no_exponents(text: str) -> bool:
    return re.search(r"\de[+-]\d", text) is None and "N*s/m" not in text


def test_the_hint_names_the_latency():
    r = checked.impedance_design(hbfd(), 100.0, delay=20.0)
    assert r.coupling is None and "latency 20 samples at the actuator" in r.hint
    edge = float(r.hint.split("b_c below ")[1].split(" N·s/m")[0])
    assert edge < 100.0 and "426.2" in r.hint and _no_exponents(r.hint)
    # the edge is the bound with the latency: just below it a coupling exists
    assert checked.impedance_design(hbfd(), 0.9 * edge, model="sampled", delay=20.0).coupling


def test_messages_write_numbers_for_people():
    r = checked.impedance_design(hbfd(), 100.0, delay=Latency(environment=1))
    assert "2.0 × 10⁵ N/m" in r.hint and _no_exponents(r.hint)
    g = impedance_guarantee(Device([1.0], [], [], 5.0, 1e-3), 10.0)
    assert "N·s/m" in g.reason and _no_exponents(g.reason)
