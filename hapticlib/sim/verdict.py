"""The stability verdict of a simulated trial."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import paper
from .simulator import Result

__all__ = ["Verdict", "stability_verdict"]


@dataclass(frozen=True)
class Verdict:
    """Stability verdict of one trial (see :func:`stability_verdict`)."""

    stable: bool
    amplitude: float
    threshold: float
    growth: float
    early: float = 0.0


def stability_verdict(result: Result, *, after: float = 0.0, window: float = 0.5, counts: float = 20.0,
                      channel: str = "x_h", smooth: float = 0.05):
    """Classify each trial as stable or unstable from its logged signals.

    The oscillation is ``channel`` (true handle position by default, both axes) minus its
    centred moving average over ``smooth`` seconds (50 ms: slow motion of the hand, drift and
    stick–slip creep are not oscillation; an instability of the coupled loop, at tens of Hz
    and above, passes). Its amplitude is the peak-to-peak over the last ``window`` seconds of
    the run. A trial is **unstable** if that amplitude exceeds
    ``threshold = counts × encoder resolution`` (default 20 counts = 0.3 mm on the HBFD).
    Quantization alone drives the sampled loop into limit cycles of a few encoder counts at
    most, so a sustained oscillation above 20 counts at the end of the run, long after the
    event at ``after`` seconds, is taken as an instability; ``growth`` reports the ratio of
    the final amplitude to the amplitude in the first window after the event (> 1: growing).

    So ``stable`` means *stable and oscillation-free* by the end of the run, the criterion the
    paper tuned its couplings by (section VI). A slowly decaying oscillation still above the
    threshold at the end counts as not stable; ``growth < 1`` tells such a run from a growing
    one, for a reader who wants the strict (linear) boundary instead.

    Returns a list of :class:`Verdict`, one per trial.
    """
    s = result.setup
    T = s.device.sample_time
    nwin = max(2, int(round(window / T)))
    k_after = int(round(after / T))
    N = result.log.shape[1]
    ns = max(1, int(round(smooth / T))) | 1  # odd length, centred
    need = k_after + 2 * nwin + 2 * (ns // 2)
    if need > N:
        raise ValueError(f"the run is too short for the verdict: it needs {need * T:g} s (event, two windows and the "
                         f"smoothing), the run has {N * T:g} s")
    q = s.encoder_resolution if s.encoder_resolution > 0 else paper.ENCODER_RESOLUTION.value
    thr = counts * q
    kernel = np.ones(ns) / ns

    def amp(seg):
        out = 0.0
        for row in seg:
            with np.errstate(all="ignore"):
                hp = row[ns // 2: row.size - ns // 2] - np.convolve(row, kernel, mode="valid")
            out = max(out, float(np.max(hp) - np.min(hp)) if np.all(np.isfinite(hp)) else math.inf)
        return out

    pad = ns // 2
    out = []
    for b in range(result.log.shape[0]):
        sig = np.stack([result.channel(channel, "x")[b], result.channel(channel, "y")[b]])
        late = amp(sig[:, N - nwin - 2 * pad:])
        early = amp(sig[:, k_after:k_after + nwin + 2 * pad])
        growth = late / early if early > 0 else (math.inf if late > 0 else 1.0)
        out.append(Verdict(stable=bool(late <= thr), amplitude=late, threshold=thr, growth=growth, early=early))
    return out
