"""The compiled time loop of the simulator (numba).

:func:`run` advances a batch of trials over samples ``k0 .. k1 - 1``. Its arguments are
structured, not positional: :class:`Params` (everything constant over a run, named fields) and
:class:`State` (the arrays the loop carries from one chunk to the next, updated in place), both
defined with the channel names in :mod:`hapticlib.sim.kernel_data` and importable from here.
Arrays of the state keep the **trial index innermost** (``z[axis, i, trial]``), so that the
exact device update of one sample runs across the whole batch in one vectorizable loop; large
batches are split into blocks that run on all cores (``prange``), one trial runs serially.
Each trial's arithmetic is the same in every path, so the results do not depend on the
batch, the blocking or the number of threads.

The coupling step rules and the contact solves are those of :mod:`hapticlib.design.steps`
(those of :mod:`hapticlib.design.couplings`), compiled here as they are (the exact sampled loop,
:mod:`hapticlib.verify.loop`, runs the same functions on arrays). The device is advanced over a
sample in **phases** (:attr:`Params.phases`): one exact step of the whole sample when nothing
nonlinear acts on it, equal sub-steps when Coulomb friction does, split where a fractional
actuator latency switches the held command; with an electrical lag of the actuator its force's
excess over the held command decays exactly over each of them (a fifth input column of the
step). The coupling's damper sees the velocity filter's output (:attr:`Params.vf_b`,
:attr:`Params.vf_a`), its spring the encoder's position. The passivity observer pairs the force
that acted over the last sample with the encoder's displacement over it; where energy channels
are logged, the device's true port work, dissipation and stored energy are accumulated with the
exact step (:mod:`hapticlib.verify.plant`). The log holds the channels of :data:`CHANNEL_NAMES`
that :attr:`Params.slots` selects.

The loop is :func:`_samples` (:func:`_block` gives it its working arrays); the steps of one
sample of one trial (sensing, coupling and environment, observer, actuator, log) are
:mod:`hapticlib.sim.kernel_steps`, the device's exact update over a phase
:mod:`hapticlib.sim.kernel_device`, all inlined into it when it is compiled.
"""

from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
from numba import config as _numba_config
from numba import njit, prange, types
from numba.core import cgutils
from numba.core.dispatcher import Dispatcher as _Dispatcher
from numba.extending import intrinsic

from ..design import steps  # the step rules the loop compiles
from . import blascheck, environment, kernel_device, kernel_steps
from .kernel_data import (
    CHANNEL_NAMES,
    DISPLAYS,
    DIVERGED_POSITION,
    ENERGY_CHANNELS,
    SIM_ENVIRONMENTS,
    Params,
    Scratch,
    State,
)
from .kernel_device import _ACROSS_FROM, _device_phase
from .kernel_steps import _actuate, _couple, _log_sample, _log_setpoint, _observe, _sense
from .kernel_steps import _impedance_form as _impedance_form  # the loop's, re-exported


def _writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def _numba_cache_dir() -> str | None:
    """Where numba can cache the compiled loop: beside the sources (numba's default) if that is
    writable, else the user's cache folder, else a folder in the system's temporary directory
    (a read-only install under a HOME that cannot be written must still run, only slower)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if _writable(Path(__file__).resolve().parents[1] / "design" / "__pycache__"):
        return None
    home = Path(os.path.expanduser("~")) / ".cache" / "numba"
    if _writable(home):
        return str(home)
    tmp = (
        Path(tempfile.gettempdir())
        / f"hapticlib-numba-{os.getuid() if hasattr(os, 'getuid') else 0}"
    )
    return str(tmp) if _writable(tmp) else None


_CACHE_CONFIGURED = False
_CACHE_FOLDER = None


def configure_cache() -> str | None:
    """Choose where numba caches the compiled loop and turn caching on for it; returns the
    folder chosen, ``None`` for numba's own choice (``NUMBA_CACHE_DIR`` if set, else beside
    the sources).

    Called by :func:`run` before the loop is first compiled (importing this module probes and
    sets nothing); once per process, later calls return at once. It first lets numba's BLAS
    check find scipy's BLAS modules without scipy.linalg's package
    (:func:`hapticlib.sim.blascheck.preload`). A folder chosen here is also
    set as ``NUMBA_CACHE_DIR`` for the processes this one starts.
    """
    global _CACHE_CONFIGURED, _CACHE_FOLDER
    if _CACHE_CONFIGURED:
        return _CACHE_FOLDER
    blascheck.preload()  # numba's registries, loaded at the first compiled call, check a BLAS
    folder = _CACHE_FOLDER = _numba_cache_dir()
    if folder:
        os.environ["NUMBA_CACHE_DIR"] = folder
        _numba_config.CACHE_DIR = folder
    stamp = _sources_stamp()
    seen = set()
    for module in (sys.modules[__name__], kernel_steps, kernel_device):
        for value in list(vars(module).values()):  # the loop's kernels, compiled with cache=False
            if (
                isinstance(value, _Dispatcher)
                and value.py_func.__module__ in _CACHED_MODULES
                and id(value) not in seen
            ):
                seen.add(id(value))
                value.enable_caching()
                _stamp_with_sources(value, stamp)
    _CACHE_CONFIGURED = True
    return folder


#: Modules whose functions the loop compiles (their caching is turned on by
#: :func:`configure_cache`; :mod:`hapticlib.sim.environment` caches its own).
_CACHED_MODULES = (__name__, kernel_steps.__name__, kernel_device.__name__, steps.__name__)


def _sources_stamp() -> str:
    """A digest of the compiled loop's source files: a cached compilation is used only while
    they all are as they were when it was made (numba's own check reads the compiled
    function's file only, not those of the functions it inlines or calls)."""
    digest = hashlib.sha256()
    for module in (sys.modules[__name__], kernel_steps, kernel_device, steps, environment):
        digest.update(Path(module.__file__).read_bytes())
    return digest.hexdigest()


def _stamp_with_sources(dispatcher, stamp: str) -> None:
    """Make ``dispatcher``'s cache check ``stamp`` (:func:`_sources_stamp`) besides its own
    file; with a numba whose cache is laid out otherwise, numba's own check only."""
    cache_file = getattr(dispatcher._cache, "_cache_file", None)
    if cache_file is not None and hasattr(cache_file, "_source_stamp"):
        cache_file._source_stamp = (cache_file._source_stamp, stamp)


__all__ = [
    "Params",
    "State",
    "CHANNEL_NAMES",
    "ENERGY_CHANNELS",
    "run",
    "DISPLAYS",
    "SIM_ENVIRONMENTS",
    "DIVERGED_POSITION",
    "configure_cache",
]


@intrinsic
def _borrowed(typingctx, value):
    """``value``, a tuple of arrays and other values (or an array), with its arrays *borrowed*:
    the same arrays without a reference count (a null meminfo), their memory owned by whoever
    holds the originals, which must outlive them.

    The loop hands only borrowed arrays to its helpers: numba counts a reference wherever an
    inlined helper takes an array, atomically, and in helpers of this size it cannot prune the
    pairs (a microsecond a sample: the loop twice as slow on one trial)."""

    def borrow(context, builder, ty, val):
        if not isinstance(ty, types.Array):
            return val
        ary = context.make_array(ty)(context, builder, value=val)
        ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
        return ary._getvalue()

    if isinstance(value, types.Array):

        def codegen(context, builder, sig, args):
            return borrow(context, builder, value, args[0])

    elif isinstance(value, types.BaseTuple):

        def codegen(context, builder, sig, args):
            out = args[0]
            for i, ty in enumerate(value.types):
                item = builder.extract_value(args[0], i)
                out = builder.insert_value(out, borrow(context, builder, ty, item), i)
            return out

    else:
        return None
    return value(value), codegen


@njit()
def _block(k0, k1, b0, b1, P, S, gains, log):
    """Samples ``k0 .. k1 - 1`` of trials ``b0 .. b1 - 1``: :func:`_samples` with its working
    arrays (held here while it borrows them)."""
    n2 = S.z.shape[1]
    nb = b1 - b0
    W = Scratch(
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros((2, nb)),
        np.zeros((2, nb)),
        np.zeros(nb),
        np.zeros(nb),
        np.zeros((n2, nb)),
        np.zeros(n2),
        np.zeros(nb),
        np.zeros(nb),
        np.zeros(n2 + 5),
    )
    _samples(k0, k1, b0, b1, P, S, W, gains, log)


@njit()
def _samples(k0, k1, b0, b1, P, S, W, gains, log):
    """Samples ``k0 .. k1 - 1`` of trials ``b0 .. b1 - 1``: each sample the steps 1 to 5 of each
    trial (:mod:`hapticlib.sim.kernel_steps`), the hand's set-point logged, then the device over
    the sample's phases (6, :mod:`hapticlib.sim.kernel_device`). On borrowed arrays
    (:func:`_borrowed`; the caller holds the originals)."""
    P, S, W, gains, log = _borrowed(P), _borrowed(S), _borrowed(W), _borrowed(gains), _borrowed(log)
    phases = P.phases
    T = P.T
    for k in range(k0, k1):
        t = k * T
        for b in range(b0, b1):
            _sense(P, S, W, k, b)  # 1. sensing
            _couple(P, S, W, b, gains)  # 2. coupling and environment
            _observe(P, S, W, k, b, log)  # 3. passivity observer and controller
            _actuate(P, S, W, b, b - b0)  # 4. actuator
            _log_sample(P, S, W, k, b, log)  # 5. log
        _log_setpoint(P, k, t, b0, b1, log)
        # 6. device, exact over each phase, the command and the set-point held
        ts = t
        for ph in range(phases.shape[0]):
            for a in range(2):
                _device_phase(P, S, W, ph, a, ts, b0)
            ts += phases[ph, 1]


@njit(parallel=True)
def _blocks(k0, k1, bounds, P, S, gains, log):
    for i in prange(bounds.shape[0] - 1):
        _block(k0, k1, bounds[i], bounds[i + 1], P, S, gains, log)


#: Batches of at least this many trials are split into blocks that run on all cores.
PARALLEL_FROM = 16


def run(
    k0: int, k1: int, P: Params, S: State, gains: np.ndarray, log: np.ndarray, threads: int = 1
) -> None:
    """Advance every trial over samples ``k0 .. k1 - 1``, writing ``log[k, column, trial]``.

    ``threads > 1`` with a batch of at least :data:`PARALLEL_FROM` trials runs blocks of
    trials in parallel; otherwise one serial loop.
    """
    configure_cache()
    nb = gains.shape[0]
    if threads > 1 and nb >= PARALLEL_FROM:
        # one block a core, each long enough to vectorize
        nblocks = max(1, min(threads, nb // _ACROSS_FROM))
        bounds = np.linspace(0, nb, nblocks + 1).round().astype(np.int64)
        _blocks(k0, k1, bounds, P, S, gains, log)
    else:
        _block(k0, k1, 0, nb, P, S, gains, log)
