"""The data of the compiled loop (:mod:`hapticlib.sim.kernel`): what it is given, what it carries.

:class:`Params` holds everything constant over a run (named fields, SI units), :class:`State`
the arrays the loop carries from one chunk of samples to the next (updated in place, the
**trial index innermost**: ``z[axis, i, trial]``). The names of the displays, environments and
logged channels are the loop's indices: :data:`DISPLAYS`, :data:`SIM_ENVIRONMENTS`,
:data:`CHANNEL_NAMES`; :class:`Scratch` is the loop's own working arrays. Plain Python, no numba.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..design.network import NETWORKS

__all__ = [
    "Params",
    "State",
    "CHANNEL_NAMES",
    "ENERGY_CHANNELS",
    "DISPLAYS",
    "SIM_ENVIRONMENTS",
    "DIVERGED_POSITION",
    "Scratch",
]

#: The registered coupling networks' displays (:data:`hapticlib.design.network.NETWORKS`), in
#: the order the compiled loop indexes its step rules by.
DISPLAYS = tuple(NETWORKS)
#: The simulator's virtual environments (section III): penalty walls, or a god-object held by
#: constraints.
SIM_ENVIRONMENTS = ("penalty", "constraint")

#: Logged channels, in kernel order (names only; units and descriptions are in the simulator).
CHANNEL_NAMES = (
    "x_h",
    "x_d",
    "v_d",
    "F_meas",
    "F_cmd",
    "F_act",
    "x_e",
    "f_w",
    "x_sp",
    "E_obs",
    "alpha",
    "W_act",
    "W_hum",
    "E_dev",
    "D_dev",
)
#: The channels of the simulator's own energy balance (:mod:`hapticlib.verify.plant`): the loop
#: computes them only where one of them is logged.
ENERGY_CHANNELS = ("W_act", "W_hum", "E_dev", "D_dev")

#: A trial whose handle or ``O_e`` leaves +-DIVERGED_POSITION metres (a thousand times the HBFD's
#: workspace) has diverged: from then on its actuator is off and its virtual side frozen. The
#: model has no actuator saturation; this cut-off keeps every number finite, however unstable
#: the loop (an explicitly integrated god-object can run away on its own).
DIVERGED_POSITION = 1e3


class Params(NamedTuple):
    """Everything constant over a run (SI units)."""

    T: float  # sample period, s
    # (2, nlen, 2n, 2n): exact step of the chain + hand over each phase length, before / after
    # the release
    Ad: np.ndarray
    # (2, nlen, 2n, 5): its inputs (F_d, F_friction, x_sp, v_sp) and, with an actuator lag, the
    # lagging force's excess over the command at the step's start (0 without one)
    Bd: np.ndarray
    # (nph, 3): per phase of a sample, [length index, length (s), 1 if the older command acts]
    phases: np.ndarray
    a_old: float  # the fraction of a sample over which the older command acts (0 to < 1)
    # (2, nlen, 2n + 5, 2n + 5): the hand's work, the dampers' dissipation and the actuator lag's
    # part of the actuator's work over each phase length, as quadratic forms of (z, u, w)
    # (hapticlib.verify.plant.energy_forms); (2, nlen, 0, 0) where no energy channel is logged
    Wh: np.ndarray
    Wd: np.ndarray
    Wa: np.ndarray
    m_dev: np.ndarray  # (n,): the device's masses (its kinetic energy), kg
    K_dev: np.ndarray  # (n, n): its stiffness matrix (its springs' energy), N/m
    t_release: float  # s (inf: never)
    display: int  # index into DISPLAYS
    environment: int  # index into SIM_ENVIRONMENTS
    k_p: float  # PD loop, N/m (admittance display)
    k_d: float  # N·s/m
    lat_whole: int  # whole samples of actuator latency
    # a fraction of a sample of actuator latency too (the phases say where it switches)
    lat_frac: bool
    lat_env: int  # samples of latency between the coupling and the environment
    coulomb: float  # N
    v_s: float  # m/s, friction regularization
    q_enc: float  # encoder step, m (0: none)
    q_f: float  # load-cell step, N (0: none)
    e_lc: int  # the load cell's element (0-based)
    k_lc: float  # its stiffness, N/m
    b_lc: float  # its damping, N·s/m
    noise: np.ndarray  # (N, 2) load-cell noise, N, or (0, 2)
    times: np.ndarray  # waypoint times, s
    pos: np.ndarray  # (nwp, 2) set-point positions, m
    radius: float  # O_e, m
    k_obj: float  # N/m
    m_e: float  # kg
    hp: np.ndarray  # scene arrays (see hapticlib.sim.environment)
    ci: np.ndarray
    pv: np.ndarray
    po: np.ndarray
    passivity: bool  # the passivity controller acts at the actuator port
    reserve: float  # J, the energy it lets the virtual side lend before it acts
    force_limit: float  # N, the actuator's force the controller's damper never drives beyond
    # the velocity filter of the coupling's damper on the first difference (b, a with a[0] = 1;
    # [1], [1]: none; hapticlib.design.velocity)
    vf_b: np.ndarray
    vf_a: np.ndarray
    lag_on: bool  # a first-order electrical lag between the held command and the force
    lag_decay: np.ndarray  # (nlen,): exp(-h / tau) over each phase length
    lag_mean: np.ndarray  # (nlen,): tau (1 - exp(-h / tau)), s: its excess's integral over h
    slots: np.ndarray  # (len(CHANNEL_NAMES),): each channel's place in the log, -1 if not logged


class State(NamedTuple):
    """What the loop carries between samples, trial index last (updated in place)."""

    z: np.ndarray  # (2, 2n, nb): positions and velocities of the chain, per axis
    xenc_prev: np.ndarray  # (2, nb): last encoder reading, m
    xe: np.ndarray  # (2, nb): O_e position, m
    ve: np.ndarray  # (2, nb): O_e velocity, m/s
    cst: np.ndarray  # (2, nb): coupling state (deflection m, or momentum N·s)
    ex: np.ndarray  # (2, nb): PD position error, m
    cmd: np.ndarray  # (2, nb, ncmd): the commands of the last samples (actuator latency), N
    # (2, nb, nenv): the environment's outputs of the last samples (F_e in N, or v_e in m/s)
    envbuf: np.ndarray
    energy: np.ndarray  # (2, nb): the passivity observer's energy, J
    f_act: np.ndarray  # (2, nb): the force the actuator applied over the last sample, N
    # (2, 3, nb): the true work through the actuator port (into the virtual side), the hand's
    # work on the handle and the energy the device dissipated, J (where energy is logged)
    work: np.ndarray
    vf_x: np.ndarray  # (2, nf, nb): the velocity filter's last inputs (first differences), m/s
    vf_y: np.ndarray  # (2, nf, nb): its last outputs, m/s
    fa: np.ndarray  # (2, nb): the lagging actuator's force at the sample's start, N
    alive: np.ndarray  # (nb,): 1.0, or 0.0 once the trial has diverged (its actuator is cut off)


class Scratch(NamedTuple):
    """The working arrays of the loop over a block of ``nb`` trials (its own, not carried over
    from one chunk of samples to the next): one trial's and one sample's."""

    vd: np.ndarray  # (2,): the trial's measured velocity (first difference), m/s
    vfb: np.ndarray  # (2,): its damper's filtered velocity less vd, m/s
    fm: np.ndarray  # (2,): its load-cell reading, N
    fd: np.ndarray  # (2,): its command, N
    fw: np.ndarray  # (2,): the walls' force on its O_e, N
    f_new: np.ndarray  # (2, nb): the commands that act over the sample, N
    f_old: np.ndarray  # (2, nb): the older ones (over its first a_old), N
    u1: np.ndarray  # (nb,): the Coulomb friction held over a phase, N
    acc: np.ndarray  # (nb,): the device update across the trials
    znew: np.ndarray  # (2n, nb): its new states
    zone: np.ndarray  # (2n,): one trial's new state (the update trial by trial)
    xn_old: np.ndarray  # (nb,): the actuator's position at a phase's start, m
    wv: np.ndarray  # (nb,): the lagging actuator's force less the command, N
    zeta: np.ndarray  # (2n + 5,): one trial's state and inputs (the energy's quadratic forms)
