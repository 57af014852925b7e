"""hapticlib: the computations of Adams, Moreyra & Hannaford, *Stability and Performance of
Haptic Displays: Theory and Experiments* (ASME IMECE 1998).

Layers, each importing only from the layers above it in this list:

* :mod:`hapticlib.paper` -- every value the paper states, with its tolerance (one home);
  :mod:`hapticlib._checks` -- the one set of input checks;
* :mod:`hapticlib.model` -- the device: :mod:`~hapticlib.model.device` (the data, eqs. 25 and
  28), :mod:`~hapticlib.model.chain` (its matrices, eqs. 25–27),
  :mod:`~hapticlib.model.discretize` (eq. 2), :mod:`~hapticlib.model.twoport` (eq. 1); every kind of
  device (chain, state-space model, measured response) answers :mod:`~hapticlib.model.kinds`;
  :mod:`~hapticlib.model.zdomain` holds what needs no device; :mod:`~hapticlib.model.human` the
  hand that holds it (a passive grasp, a scripted intent);
* :mod:`hapticlib.design` -- :mod:`~hapticlib.design.couplings` (eqs. 3–6, 13, 15–18, 30;
  their step rules in :mod:`~hapticlib.design.steps`), registered as one protocol by
  :mod:`~hapticlib.design.network`; :mod:`~hapticlib.design.impedance` (eqs. 7–12),
  :mod:`~hapticlib.design.admittance` (eqs. 14, 19–24), :mod:`~hapticlib.design.zwidth` (Fig. 6
  figures and reports);
* :mod:`hapticlib.verify` -- the exact sampled loop and what is verified in it:
  :mod:`~hapticlib.verify.latencies`, :mod:`~hapticlib.verify.plant` (the exact discrete plant),
  :mod:`~hapticlib.verify.loop`, :mod:`~hapticlib.verify.terminations`,
  :mod:`~hapticlib.verify.search` (a search of passive terminations),
  :mod:`~hapticlib.verify.exact` (closed-form anchors), :mod:`~hapticlib.verify.checked` (the
  verified designs, one driver over each display's :mod:`~hapticlib.verify.problems`, with
  :mod:`~hapticlib.verify.guarantee`, :mod:`~hapticlib.verify.margins` and
  :mod:`~hapticlib.verify.maps`);
* :mod:`hapticlib.sim` -- the time-domain stand-in for the experiments, on the plant and
  latencies of :mod:`hapticlib.verify`: :mod:`~hapticlib.sim.environment` (eq. 29, god-object),
  :mod:`~hapticlib.sim.kernel`, :mod:`~hapticlib.sim.simulator`, :mod:`~hapticlib.sim.verdict`,
  :mod:`~hapticlib.sim.passivity`;
* :mod:`hapticlib.io` -- files: :mod:`~hapticlib.io.devicefile`, :mod:`~hapticlib.io.scenario`,
  :mod:`~hapticlib.io.logs` (the one writer, of a file or a set of files),
  :mod:`~hapticlib.io.files`;
* :mod:`hapticlib.report` -- the book's results, an optional layer that needs the ``book``
  extra (pandas, matplotlib, tqdm, myst-nb) and that no layer above imports but the command
  line's book verbs: :mod:`~hapticlib.report.experiments`,
  :mod:`~hapticlib.report.regenerate`, :mod:`~hapticlib.report.fidelity` (the table of the
  paper's claims, :mod:`~hapticlib.report.claims`, evaluated by :mod:`~hapticlib.report.tally`),
  :mod:`~hapticlib.report.plotting`;
* :mod:`hapticlib.cli` -- ``python -m hapticlib``.

Importing :mod:`hapticlib` imports none of them; :data:`EQUATIONS` says where each equation of
the paper is implemented.
"""

__version__ = "0.1.0"

#: Equation of the paper -> the function or class that implements it.
EQUATIONS = {
    "eq. (1)": "hapticlib.model.twoport.llewellyn",
    "eq. (2)": "hapticlib.model.discretize.chain_twoport",
    "eq. (3)": "hapticlib.design.couplings.SpringDamperCoupling",
    "eq. (4)": "hapticlib.design.couplings.SpringDamperCoupling.impedance",
    "eq. (5)": "hapticlib.design.couplings.hybrid_form_step",
    "eq. (6)": "hapticlib.design.couplings.impedance_form_step",
    "eq. (7)": "hapticlib.design.impedance.impedance_interface",
    "eq. (8)": "hapticlib.model.twoport.llewellyn",
    "eq. (9)": "hapticlib.design.impedance.impedance_bound",
    "eq. (10)": "hapticlib.design.impedance.impedance_Yp",
    "eq. (11)": "hapticlib.design.impedance.impedance_zwidth",
    "eq. (12)": "hapticlib.design.impedance.impedance_zwidth",
    "eq. (13)": "hapticlib.design.couplings.PDController",
    "eq. (14)": "hapticlib.design.admittance.admittance_display",
    "eq. (15)": "hapticlib.design.couplings.MassDamperCoupling",
    "eq. (16)": "hapticlib.design.couplings.MassDamperCoupling.admittance",
    "eq. (17)": "hapticlib.design.couplings.admittance_form_step",
    "eq. (18)": "hapticlib.design.couplings.alternate_hybrid_form_step",
    "eq. (19)": "hapticlib.design.admittance.admittance_interface",
    "eq. (20)": "hapticlib.model.twoport.llewellyn",
    "eq. (21)": "hapticlib.design.admittance.admittance_bound",
    "eq. (22)": "hapticlib.design.admittance.admittance_Yp",
    "eq. (23)": "hapticlib.design.admittance.admittance_zwidth",
    "eq. (24)": "hapticlib.design.admittance.admittance_zwidth",
    "eq. (25)": "hapticlib.model.device.Device",
    "eq. (26)": "hapticlib.model.discretize.continuous_admittance",
    "eq. (27)": "hapticlib.model.chain.measured_force_row",
    "eq. (28)": "hapticlib.model.device.damping_from_ratio",
    "eq. (29)": "hapticlib.sim.environment.penalty_step",
    "eq. (30)": "hapticlib.design.couplings.PDController.gain",
}
