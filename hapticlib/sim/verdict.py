"""The stability verdict of a simulated trial, named: stable, limit cycle, unstable, not excited.

**The oscillation** is the logged channel (the true handle position, both axes) high-passed at
``highpass`` (5 Hz: a 4th-order Butterworth run forwards and backwards, so without phase; its
gain is within 0.5 % of 1 from 10 Hz up and ``(f/5 Hz)^8`` below, so that the hand's slow
motion, drift and stick-slip creep are not oscillation, and a loop's oscillation at 10 Hz and
above is measured at its true amplitude), one period of the cut-off left out at each end where
the filter settles. Its **envelope** is the peak-to-peak in successive windows of ``envelope``
seconds (0.1 s), from one window after the event (release or grasp) to the end.

**The fit.** The growth rate ``sigma`` (1/s) is the least-squares slope of the envelope's
logarithm against time over the later half of those windows (where the slowest mode
dominates), leaving out windows at the rounding floor (:data:`FLOOR`); its **noise** is the
slope's standard error from the fit's residuals, ``se = sqrt(sum r^2 / (n - 2) / sum (t -
t_mean)^2)``. A rate counts as growth (or decay) only if it is both beyond ``growth_tol``
(0.05 1/s: less than 5 % a second is no change a user would see in a run) and beyond
``significance`` (2) standard errors of the fit: an envelope that a quantizer's dither makes
jump by 30 % from window to window fits rates of +-1 1/s that are noise.

**The verdicts** (:attr:`Verdict.verdict`), in this order:

- ``"not excited"``: nothing moved the loop: no verdict, and ``stable`` is False because
  nothing was shown stable. Either the handle moved less than :data:`EXCITED` over the run, or
  the controller's input never changed on either axis, so that the loop never acted and its
  stability was never tried, however much the handle itself moved: on the impedance display
  the encoder never read a change (``v_d`` zero throughout: a push below one encoder count,
  15 µm on the HBFD), on the admittance display the load cell's reading ``F_meas``, the
  coupling's input, never changed (a force below its resolution, 0.05 N). That second test
  reads a run of the simulator whose log holds the channel; a :class:`Result` built by hand
  from a signal (without ``diverged``) is judged on that signal alone.
  :attr:`Verdict.excite` says what was seen and what would excite the loop.
- ``"unstable"``: the trial diverged (its handle left +-1 km, :data:`hapticlib.sim.kernel.
  DIVERGED_POSITION`; ``reason`` "diverged", an infinite rate), or its envelope grows
  (``reason`` "growing": ``sigma`` above the tolerance and the fit's noise), at any amplitude;
  :attr:`Verdict.doubling_time` is ``ln 2 / sigma``.
- ``"stable"``: the last window's oscillation is at the quantization level (at most
  ``quantization`` encoder counts peak-to-peak, 5 by default, or :data:`LEVEL` without an
  encoder; ``reason`` "quantization level" or "at rest"), or the envelope decays (``reason``
  "decaying": ``sigma`` below minus the tolerance and the fit's noise, and the last window no
  larger than the largest early one). A stable loop of the HBFD stand-in (stable in the exact
  loop without quantization) ends in a dither of up to about 4.6 encoder counts (the impedance
  display's constraint sweeps), which is what 5 counts admits; a swing that is sustained above it
  is not the quantizer's dither of a stable loop but an oscillation the loop keeps up.
- ``"limit cycle"``: everything else: bounded in the run (not growing beyond its fit's noise),
  not decaying, and above the quantization level at the end (``reason`` "sustained"). Its
  amplitude in counts (:attr:`Verdict.amplitude_counts`) and frequency
  (:attr:`Verdict.frequency_hz`, from the zero crossings of the last window) are reported. **A
  limit cycle is not a stable coupling** (``stable`` is False): the paper tuned its couplings to
  be "stable and oscillation-free" (section VI), and a loop that keeps an oscillation up above
  the quantizer's dither is neither; every boundary of the experiments is read off ``stable``.

``oscillation_free`` -- the paper's **tuning criterion** ("stable and oscillation-free",
section VI) -- is the verdict ``stable`` and a last ``window`` seconds' peak-to-peak oscillation
of at most ``counts`` encoder counts (20 = 0.3 mm on the HBFD). A slowly decaying oscillation
still above it at the end is stable but not oscillation-free.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _checks, paper
from ..design.network import network
from ..errors import InputError
from .simulator import Result

__all__ = ["Verdict", "stability_verdict", "verdict_span"]

#: Below this (m) an oscillation is rounding noise, not motion.
FLOOR = 1e-9
#: An oscillation at most this large (m) at the end counts as nothing, quantized or not: a
#: hundredth of the HBFD's encoder count, above what the hand's slow motion leaks through the
#: high-pass (``(f/5 Hz)^8`` of it: 3e-8 m of a 10 mm motion at 1 Hz), which a run without an
#: encoder would otherwise read as an oscillation of its own.
LEVEL = 1.5e-7


#: m: a handle that moves less than this over the whole run was not excited: no verdict.
EXCITED = 1e-15


#: The verdicts, by name.
VERDICTS = ("stable", "limit cycle", "unstable", "not excited")


@dataclass(frozen=True)
class Verdict:
    """The verdict of one trial (module doc; :func:`stability_verdict`).

    Attributes
    ----------
    verdict : str
        One of :data:`VERDICTS`.
    stable : bool
        ``verdict == "stable"`` (a limit cycle is not stable).
    growth_rate : float
        ``sigma``, the fitted growth rate of the envelope, 1/s (``nan`` when the oscillation is
        at the rounding floor throughout, ``inf`` for a diverged trial).
    reason : str
        What the verdict rests on: ``"decaying"``, ``"quantization level"``, ``"at rest"``
        (stable); ``"sustained"`` (limit cycle); ``"growing"``, ``"diverged"`` (unstable);
        ``"not excited"``.
    oscillation_free : bool
        The paper's tuning criterion: ``stable`` and the last window's peak-to-peak at most
        ``threshold``.
    amplitude : float
        Peak-to-peak oscillation over the last ``window`` seconds, m.
    threshold : float
        The tuning criterion's ``counts`` encoder counts, m.
    growth_se : float
        The standard error of ``growth_rate`` from the fit's residuals, 1/s (``nan`` where
        there was no fit).
    amplitude_counts : float
        ``amplitude`` in encoder counts (of the paper's 0.015 mm where the run has no encoder).
    frequency_hz : float
        The oscillation's frequency over the last window, from its zero crossings, Hz (``nan``
        where it does not oscillate).
    level : float
        The quantization level the verdict used, m peak-to-peak.
    excite : str
        Of a trial not excited: what was seen and what would excite the loop (``""``
        otherwise).
    """

    stable: bool
    growth_rate: float
    reason: str
    oscillation_free: bool
    amplitude: float
    threshold: float
    verdict: str = "stable"
    growth_se: float = math.nan
    amplitude_counts: float = math.nan
    frequency_hz: float = math.nan
    level: float = math.nan
    excite: str = ""

    @property
    def doubling_time(self) -> float:
        """``ln 2 / sigma`` (s) of a growing oscillation; ``inf`` where it does not grow, 0 where
        it diverged."""
        if self.reason == "diverged":
            return 0.0
        if self.verdict != "unstable" or not self.growth_rate > 0:
            return math.inf
        return math.log(2.0) / self.growth_rate

    def describe(self) -> str:
        """One line for a reader."""
        if self.verdict == "not excited":
            return f"not excited: no verdict ({self.excite or 'nothing moved the loop'})"
        if self.reason == "diverged":
            return "unstable: diverged (the handle left 1 km; the actuator was cut off)"
        if self.verdict == "unstable":
            return (
                f"unstable: growing at {self.growth_rate:.3g} 1/s (+-{self.growth_se:.2g}), "
                f"doubling every {self.doubling_time:.3g} s"
            )
        if self.verdict == "limit cycle":
            f = f" at {self.frequency_hz:.3g} Hz" if math.isfinite(self.frequency_hz) else ""
            return (
                f"limit cycle: sustained {self.amplitude_counts:.3g} encoder counts peak-to-peak"
                f"{f} (growth rate {self.growth_rate:.3g} +- {self.growth_se:.2g} 1/s)"
            )
        return f"stable ({self.reason})"

    def to_dict(self) -> dict:
        """The JSON the command line prints (:data:`~hapticlib.io.json_fields.JSON_FIELDS`)."""
        return {
            "verdict": self.verdict,
            "stable": self.stable,
            "reason": self.reason,
            "growth_rate": self.growth_rate,
            "growth_rate_se": self.growth_se,
            "doubling_time_s": self.doubling_time,
            "amplitude_m": self.amplitude,
            "amplitude_counts": self.amplitude_counts,
            "frequency_hz": self.frequency_hz,
            "level_m": self.level,
            "oscillation_free": self.oscillation_free,
            "threshold_m": self.threshold,
            "excite": self.excite or None,
        }

    as_dict = to_dict  # the older name


def _still() -> str:
    """Why a trial that did not move is not excited, and what would excite it."""
    return (
        "nothing moved the loop: the handle stayed at rest; push, grasp or start it away from rest"
    )


def _idle(s, moved: float, channel: str, held: tuple) -> str:
    """Why a trial whose controller's input never changed (the encoder's velocity ``v_d``, or on
    the admittance display the load cell's ``F_meas``) is not excited, and what would excite
    it."""
    from ..units import quantity

    seen = f"the handle moved {quantity(moved, 'm', 3)} in all"
    if channel == "v_d":
        count = quantity(s.encoder_resolution, "m", 3)
        return (
            f"the encoder never read a change, so the loop never acted: {seen} and one encoder "
            f"count is {count}; a push of more than one count would excite it"
        )
    value = " and ".join(quantity(f, "N") for f in dict.fromkeys(held))
    excite = "a force on the handle"
    if s.force_resolution > 0:
        resolution = quantity(s.force_resolution, "N", 3)
        seen += f" and the load cell resolves {resolution}"
        excite += f" of more than {resolution}"
    return (
        f"the load cell's reading F_meas stayed {value} throughout, so the coupling, whose input "
        f"it is, was never driven: {seen}; {excite} would excite it"
    )


def _fit(t: np.ndarray, e: np.ndarray):
    """Slope of ``log e`` against ``t`` and its standard error, over the points above the
    rounding floor (``(nan, nan)`` with fewer than 2; the error ``inf`` with exactly 2)."""
    ok = e > FLOOR
    if ok.sum() < 2:
        return math.nan, math.nan
    x, y = t[ok], np.log(e[ok])
    dx = x - x.mean()
    sxx = float(dx @ dx)
    slope = float(dx @ (y - y.mean())) / sxx
    if x.size < 3:
        return slope, math.inf
    r = (y - y.mean()) - slope * dx
    return slope, math.sqrt(float(r @ r) / (x.size - 2) / sxx)


def _frequency(seg: np.ndarray, T: float) -> float:
    """Hz from the zero crossings of a detrended segment (``nan`` with fewer than 2)."""
    s = np.signbit(seg - np.median(seg))
    n = int(np.count_nonzero(s[1:] != s[:-1]))
    return n / (2.0 * seg.size * T) if n >= 2 else math.nan


def _highpass(x: np.ndarray, fc: float, T: float) -> np.ndarray:
    """``x`` high-passed along its last axis: a 4th-order Butterworth at ``fc`` Hz run forwards
    and backwards (zero phase; its gain ``1 / (1 + (fc/f)^8)``: within 0.5 % of 1 from twice
    ``fc`` up, ``(f/fc)^8`` of the slow motion below it)."""
    # scipy.signal's butter and sosfiltfilt, bit for bit, without importing scipy.signal (0.4 s)
    from .highpass import butter_highpass_sos, sosfiltfilt

    sos = butter_highpass_sos(fc, 1.0 / T)
    # the line through the ends taken out first: the filter's edges then settle from rest
    k = np.arange(x.shape[-1]) / max(1, x.shape[-1] - 1)
    line = x[..., :1] + (x[..., -1:] - x[..., :1]) * k
    return sosfiltfilt(sos, x - line)


def _pad(T: float, highpass: float) -> int:
    """Samples cut at each end of the filtered signal, where the high-pass settles: two
    periods of its cut-off (its response to the record's ends has decayed to below 1 % of the
    oscillation there)."""
    return max(1, int(round(2.0 / (highpass * T))))


def verdict_span(
    T: float,
    *,
    after: float = 0.0,
    window: float = 0.5,
    highpass: float = 5.0,
    envelope: float = 0.1,
) -> float:
    """The shortest run (s) :func:`stability_verdict` can judge with these settings: after the
    event, one envelope window to skip and three to fit, and a last ``window`` that starts after
    the event, all inside the filtered signal (a period of the high-pass cut off at each end,
    where it settles)."""
    nwin = max(2, int(round(window / T)))
    nenv = max(2, int(round(envelope / T)))
    pad = _pad(T, highpass)
    k0 = max(int(round(after / T)), pad)
    return (max(k0 + 4 * nenv, k0 + nwin) + pad) * T


def stability_verdict(
    result: Result,
    *,
    after: float = 0.0,
    window: float = 0.5,
    counts: float = 20.0,
    quantization: float = 5.0,
    envelope: float = 0.1,
    growth_tol: float = 0.05,
    significance: float = 2.0,
    channel: str = "x_h",
    highpass: float = 5.0,
) -> list:
    """Judge each trial of a run: the named verdict and the tuning criterion (module doc).

    Parameters
    ----------
    result : Result
    after : float
        The event (s): the oscillation is judged after it.
    window : float
        Seconds of the tuning criterion's window (and of the limit cycle's amplitude).
    counts : float
        The tuning criterion's threshold in encoder counts.
    quantization : float
        Encoder counts of peak-to-peak oscillation that count as the quantization level.
    envelope : float
        Length of the envelope's windows, s.
    growth_tol : float
        1/s: growth or decay rates within it are no change.
    significance : float
        Standard errors of the fit a rate must exceed to count as growth or decay.
    channel : str
        The logged channel judged (both axes).
    highpass : float
        Hz: the cut-off below which motion is not oscillation (the hand's slow motion).

    Returns
    -------
    list of Verdict, one per trial.
    """
    _checks.instance("result", result, Result)
    s = result.setup
    T = s.device.sample_time
    N = result.log.shape[1]
    _check_options(
        T, N, after, window, counts, quantization, envelope, growth_tol, significance, highpass
    )
    nwin = max(2, int(round(window / T)))
    nenv = max(2, int(round(envelope / T)))
    pad = _pad(T, highpass)  # cut at each end, where the high-pass settles
    k_after = int(round(after / T))
    q = s.encoder_resolution if s.encoder_resolution > 0 else paper.ENCODER_RESOLUTION.value
    thr = counts * q
    level = max(quantization * s.encoder_resolution, LEVEL)
    diverged = (
        result.diverged
        if result.diverged is not None
        else np.zeros(result.log.shape[0], dtype=bool)
    )
    # the oscillation, both axes: (nb, 2, N - 2 pad), sample k of it is sample k + pad of the run
    sig = np.stack([result.channel(channel, "x"), result.channel(channel, "y")], axis=1)
    hp = _highpass(sig, highpass, T)[..., pad : N - pad]

    def p2p(a, b):  # peak-to-peak over samples a..b of the run (both axes), per trial
        seg = hp[..., a - pad : b - pad]
        return (seg.max(axis=-1) - seg.min(axis=-1)).max(axis=-1)

    k0 = max(k_after, pad)
    late = p2p(N - pad - nwin, N - pad)
    starts = np.arange(k0 + nenv, N - pad - nenv + 1, nenv)
    env = np.stack([p2p(a, a + nenv) for a in starts], axis=-1)  # (nb, nwindows)
    t_env = (starts + nenv / 2) * T
    # a run nothing moved (at rest from the start, no push, no grasp) says nothing of its loop,
    # nor does one whose controller's input never changed (the loop never acted)
    moved = np.ptp(sig, axis=-1).max(axis=-1)
    still = moved <= EXCITED
    idle = [None] * still.size  # per trial: (channel, its values on x and y) if it never changed
    _unchanged_input(result, idle)
    at_rest = "quantization level" if s.encoder_resolution > 0 else "at rest"
    out = []
    for b in range(env.shape[0]):
        common = dict(threshold=thr, level=level, amplitude_counts=float(late[b] / q))
        if (still[b] or idle[b] is not None) and not diverged[b]:
            why = _still() if still[b] else _idle(s, float(moved[b]), *idle[b])
            out.append(
                Verdict(
                    False,
                    math.nan,
                    "not excited",
                    False,
                    float(late[b]) if not still[b] else 0.0,
                    verdict="not excited",
                    excite=why,
                    **{**common, "amplitude_counts": float(late[b] / q) if not still[b] else 0.0},
                )
            )
            continue
        if diverged[b]:
            out.append(
                Verdict(
                    False, math.inf, "diverged", False, float(late[b]), verdict="unstable", **common
                )
            )
            continue
        tail = hp[b, :, -nwin:]
        out.append(
            _judged(
                env[b], t_env, tail, float(late[b]), T, at_rest, growth_tol, significance, common
            )
        )
    return out


def _check_options(
    T, N, after, window, counts, quantization, envelope, growth_tol, significance, highpass
) -> None:
    """:func:`stability_verdict`'s options checked, and a run of ``N`` samples of ``T`` long
    enough for them."""
    for name, v in (("after", after), ("counts", counts), ("quantization", quantization)):
        _checks.number(name, v, nonnegative=True)
    for name, v in (
        ("window", window),
        ("envelope", envelope),
        ("growth_tol", growth_tol),
        ("significance", significance),
        ("highpass", highpass),
    ):
        _checks.number(name, v, positive=True)
    if not highpass < 0.5 / T:
        raise InputError(
            f"highpass must be below the Nyquist frequency {0.5 / T:g} Hz, got {highpass!r}"
        )
    need = verdict_span(T, after=after, window=window, highpass=highpass, envelope=envelope)
    if need > N * T * (1.0 + 1e-9):
        raise InputError(
            f"the run is too short for the verdict: it needs {need:g} s (the event, the windows "
            f"and the smoothing), the run has {N * T:g} s"
        )


def _unchanged_input(result: Result, idle: list) -> None:
    """Mark in ``idle`` the trials whose controller never saw its input change: ``(channel, its
    values on x and y)``. The input is the encoder on the impedance display, the load cell on
    the admittance display (the coupling's input; the PD loop alone holds the device there);
    only a run of the simulator's own (with its ``diverged``) says."""
    watched = network(result.setup.display).reads
    if watched in result.channels and result.diverged is not None:
        f = np.stack([result.channel(watched, "x"), result.channel(watched, "y")], axis=1)
        for b in np.flatnonzero(np.ptp(f, axis=-1).max(axis=-1) == 0.0):
            idle[b] = (watched, tuple(float(x) for x in f[b, :, 0]))


def _judged(e, t_env, tail, late, T, at_rest, growth_tol, significance, common) -> Verdict:
    """The verdict of a trial that moved and did not diverge, from its envelope ``e`` (at times
    ``t_env``), its high-passed oscillation over the last window ``tail`` (both axes) and that
    window's peak-to-peak ``late``."""
    level = common["level"]
    half = slice(len(e) // 2, None)
    sigma, se = _fit(t_env[half], e[half])
    noise = significance * se if math.isfinite(se) else math.inf
    grows = math.isfinite(sigma) and sigma > growth_tol and sigma > noise
    decays = math.isfinite(sigma) and sigma < -growth_tol and -sigma > noise
    if e[-1] <= level:
        verdict, reason = "stable", at_rest
    elif grows:
        verdict, reason = "unstable", "growing"
    elif decays and e[-1] <= e[: len(e) // 2 + 1].max():
        verdict, reason = "stable", "decaying"
    else:
        verdict, reason = "limit cycle", "sustained"
    axis = int(np.argmax(np.ptp(tail, axis=-1)))
    freq = _frequency(tail[axis], T) if verdict == "limit cycle" else math.nan
    stable = verdict == "stable"
    return Verdict(
        stable,
        sigma,
        reason,
        bool(stable and late <= common["threshold"]),
        late,
        verdict=verdict,
        growth_se=se,
        frequency_hz=freq,
        **common,
    )
