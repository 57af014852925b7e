"""Issue 35, item 3: the verdict's high-pass (:mod:`hapticlib.sim.highpass`) is scipy.signal's
``butter`` + ``sosfiltfilt`` bit for bit, without importing scipy.signal.

Every comparison here is exact (``np.array_equal``): the module repeats scipy's own operations in
scipy's order, and the stored experiment logs (``data/``) depend on the verdicts these bits give.
"""

import textwrap

import numpy as np
import pytest
from helpers import ROOT, run_python
from scipy.signal import butter, sosfiltfilt

from hapticlib.sim import highpass as hp
from hapticlib.sim import verdict

#: The minimum length scipy accepts: more than the pad, 3 * (2 * 2 sections + 1) = 15 samples.
MIN_LEN = 16


def _scipy_sos(fc, T):
    return butter(4, fc, btype="highpass", fs=1.0 / T, output="sos")


def _cases(seed, count):
    """(fc, T) pairs: cut-offs 0.5-50 Hz, sample times 1e-4-1e-2 s (log-uniform), below
    Nyquist."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        fc = float(rng.uniform(0.5, 50.0))
        T = float(10 ** rng.uniform(-4, -2))
        if fc < 0.5 / T:
            out.append((fc, T))
    return out


EDGES = [(0.5, 1e-4), (50.0, 1e-4), (0.5, 1e-2), (49.0, 1e-2), (5.0, 1e-3), (10.0, 1e-3)]


def test_the_sections_are_butters_bit_for_bit():
    cases = EDGES + _cases(0, 500)
    for fc, T in cases:
        # exact: the same numpy operations as scipy's butter -> zpk2sos, in the same order
        assert np.array_equal(hp.butter_highpass_sos(fc, 1.0 / T), _scipy_sos(fc, T)), (fc, T)
    assert len(cases) == 506


def _signal(rng, shape, kind):
    scale = 10 ** rng.uniform(-14, 8)  # tiny (rounding-floor) to huge amplitudes
    if kind == "noise":
        return scale * rng.standard_normal(shape)
    n = shape[-1]
    t = np.arange(n)
    f = rng.uniform(0.001, 0.45)  # cycles per sample
    tone = np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    drift = rng.standard_normal(shape[:-1] + (1,)) * t / n
    return scale * (tone + 3 * drift + 0.01 * rng.standard_normal(shape))


LENGTHS = [MIN_LEN, MIN_LEN + 1, MIN_LEN + 4, 31, 64, 257, 1000, 4001]
SHAPES = [lambda n: (n,), lambda n: (3, n), lambda n: (4, 2, n), lambda n: (1, 2, n)]


@pytest.mark.parametrize("seed", range(6))
def test_the_filtering_is_sosfiltfilts_bit_for_bit(seed):
    rng = np.random.default_rng(100 + seed)
    checked = 0
    for (fc, T), n in zip(_cases(seed + 10, 2 * len(LENGTHS)), LENGTHS * 2, strict=True):
        for shape in SHAPES:
            for kind in ("noise", "tone"):
                x = _signal(rng, shape(n), kind)
                want = sosfiltfilt(_scipy_sos(fc, T), x, axis=-1)
                got = hp.highpass(x, fc, T)
                # exact: scipy's operations, and its per-sample loop's, in scipy's order
                assert got.shape == want.shape and got.dtype == want.dtype
                assert np.array_equal(got, want), (fc, T, shape(n), kind)
                checked += 1
    assert checked == 2 * len(LENGTHS) * len(SHAPES) * 2


def test_the_verdicts_highpass_is_the_scipy_one():
    """``verdict._highpass`` (the line through the ends taken out, then filtered) against the
    code it replaced, on signals shaped as the verdict's (trials, 2 axes, samples)."""

    def scipy_highpass(x, fc, T):
        sos = butter(4, fc, btype="highpass", fs=1.0 / T, output="sos")
        k = np.arange(x.shape[-1]) / max(1, x.shape[-1] - 1)
        line = x[..., :1] + (x[..., -1:] - x[..., :1]) * k
        return sosfiltfilt(sos, x - line, axis=-1)

    rng = np.random.default_rng(7)
    for fc, T, shape in [
        (5.0, 1e-3, (1, 2, 3000)),
        (5.0, 1e-3, (40, 2, 2500)),
        (5.0, 1e-4, (3, 2, 20000)),
        (20.0, 5e-3, (2, 2, 50)),
    ]:
        x = np.cumsum(rng.standard_normal(shape), axis=-1) * 1e-5 + 0.01
        # exact: see the module's docstring
        assert np.array_equal(verdict._highpass(x, fc, T), scipy_highpass(x, fc, T))


def test_the_input_is_not_changed_and_views_are_accepted():
    rng = np.random.default_rng(3)
    x = rng.standard_normal((3, 2, 500))
    view = x[:, :, ::2]  # not contiguous
    keep = view.copy()
    got = hp.highpass(view, 5.0, 1e-3)
    assert np.array_equal(view, keep)  # exact: not written to
    assert np.array_equal(got, sosfiltfilt(_scipy_sos(5.0, 1e-3), view, axis=-1))


def test_a_too_short_signal_or_a_cutoff_above_nyquist_is_refused_as_by_scipy():
    x = np.zeros(MIN_LEN - 1)
    with pytest.raises(ValueError, match="greater than padlen"):
        sosfiltfilt(_scipy_sos(5.0, 1e-3), x)
    with pytest.raises(ValueError, match="greater than padlen"):
        hp.highpass(x, 5.0, 1e-3)
    with pytest.raises(ValueError, match="critical frequencies"):
        hp.butter_highpass_sos(600.0, 1000.0)


PROBE = textwrap.dedent("""
    import sys
    import numpy as np
    from hapticlib.sim.highpass import highpass
    y = highpass(np.sin(np.arange(300) * 0.3), 5.0, 1e-3)
    print(y.shape, 'scipy.signal' in sys.modules)
""")


def test_it_imports_no_scipy_signal():
    res = run_python(["-c", PROBE], cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "(300,) False", res.stdout
