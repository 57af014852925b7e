"""The coupling networks as one protocol (:mod:`hapticlib.design.network`), and the shape of
the library it keeps: no display-name branches outside the book's machinery, modules and
functions of a readable size."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest

from hapticlib.design import network as net_mod
from hapticlib.design.couplings import MassDamperCoupling, SpringDamperCoupling
from hapticlib.design.network import NETWORKS, Coupling, check_pairs, network, register
from hapticlib.errors import InputError

PACKAGE = Path(__file__).resolve().parents[1] / "hapticlib"
#: The book's machinery: the experiments and the notebooks' helpers, not the library.
BOOK = PACKAGE / "report"
#: The issue's limits (issue 33): a module, a function, display-name comparisons.
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 120
MAX_DISPLAY_COMPARISONS = 5


def test_the_two_networks_are_registered_in_the_simulators_order():
    assert list(NETWORKS) == ["impedance", "admittance"]
    assert network("impedance") is SpringDamperCoupling
    assert network("admittance") is MassDamperCoupling
    for cls in NETWORKS.values():
        assert isinstance(cls(2.0, 3.0), Coupling)


def test_a_bad_display_names_the_registered_ones():
    with pytest.raises(InputError, match="display must be one of 'impedance', 'admittance'"):
        network("impedence")


@pytest.mark.parametrize("cls", [SpringDamperCoupling, MassDamperCoupling])
def test_a_coupling_is_its_gains_and_scales_toward_instability(cls):
    c = cls(40.0, 2.0)
    assert cls(*c.gains) == c and network(cls.display) is cls
    assert [getattr(c, n) for n in cls.gain_names] == list(c.gains)
    s = c.scaled(2.0)
    # a stiffer spring, a lighter mass: the first gain moves the way the design's limit lies
    assert s.gains[0] == (80.0 if cls.designs_largest else 20.0) and s.gains[1] == 2.0
    assert cls.gain_keys[0].startswith(cls.gain_names[0])


def test_registration_refuses_an_incomplete_or_a_second_network(monkeypatch):
    monkeypatch.setattr(net_mod, "NETWORKS", dict(NETWORKS))

    class Half:
        display: ClassVar[str] = "half"

    with pytest.raises(TypeError, match="does not implement Coupling: no gain_names"):
        register(Half)

    @dataclasses.dataclass(frozen=True)
    class Twin(SpringDamperCoupling):
        pass

    with pytest.raises(TypeError, match="already registered"):
        register(Twin)


def test_a_new_network_is_one_class_and_a_registration(monkeypatch):
    """A spring–damper with a series mass (the issue's example), registered by its own class:
    the registry names it, checks it and answers for it with nothing else changed."""
    monkeypatch.setattr(net_mod, "NETWORKS", dict(NETWORKS))

    @dataclasses.dataclass(frozen=True)
    class SeriesMassSpring:
        k_c: float
        m_s: float
        display: ClassVar[str] = "series-mass"
        gain_names: ClassVar[tuple] = ("k_c", "m_s")
        gain_units: ClassVar[tuple] = ("N/m", "kg")
        gain_keys: ClassVar[tuple] = ("k_c_Npm", "m_s_kg")
        designs_largest: ClassVar[bool] = True
        state_names: ClassVar[tuple] = ("dx", "v_s")
        needs_controller: ClassVar[bool] = False
        paper_environment: ClassVar[str] = "penalty"
        reads: ClassVar[str] = "v_d"

        @property
        def gains(self):
            return self.k_c, self.m_s

        def scaled(self, g):
            return SeriesMassSpring(self.k_c * g, self.m_s)

        def impedance(self, w, sample_time):
            s = 1j * np.asarray(w, dtype=float)
            return 1.0 / (s / self.k_c + 1.0 / (self.m_s * s))

        @staticmethod
        def loop_block(ctx):
            raise NotImplementedError

    register(SeriesMassSpring)
    assert net_mod.network("series-mass") is SeriesMassSpring
    assert isinstance(SeriesMassSpring(1.0, 2.0), Coupling)


def _library_modules():
    return [p for p in sorted(PACKAGE.rglob("*.py")) if BOOK not in p.parents]


def _display_comparisons(path: Path) -> list:
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Compare):
            for side in (node.left, *node.comparators):
                items = side.elts if isinstance(side, (ast.Tuple, ast.List, ast.Set)) else [side]
                if any(
                    isinstance(e, ast.Constant) and e.value in ("impedance", "admittance")
                    for e in items
                ):
                    found.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}")
    return found


def test_the_library_asks_the_coupling_not_the_display_name():
    found = [c for p in _library_modules() for c in _display_comparisons(p)]
    assert len(found) <= MAX_DISPLAY_COMPARISONS, found


def test_modules_and_functions_are_of_a_readable_size():
    long_modules, long_functions = [], []
    for p in sorted(PACKAGE.rglob("*.py")):
        text = p.read_text(encoding="utf-8")
        if text.count("\n") > MAX_MODULE_LINES:
            long_modules.append(f"{p.relative_to(PACKAGE.parent)}: {text.count(chr(10))}")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long_functions.append(f"{p.relative_to(PACKAGE.parent)}:{node.name}: {n}")
    assert not long_modules and not long_functions, (long_modules, long_functions)


def test_simulate_takes_couplings_as_it_takes_their_gains():
    from hapticlib.model.device import hbfd
    from hapticlib.sim.simulator import Setup, simulate

    setup = Setup(device=hbfd(), display="impedance", environment="penalty", duration=0.05)
    pair = [SpringDamperCoupling(5e4, 100.0), SpringDamperCoupling(2e4, 50.0)]
    by_coupling = simulate(setup, pair, progress=False)
    by_gains = simulate(setup, np.array([c.gains for c in pair]), progress=False)
    assert np.array_equal(by_coupling.log, by_gains.log)
    one = simulate(setup, pair[0], progress=False)
    assert np.array_equal(one.log[:1], by_gains.log[:1])
    with pytest.raises(InputError, match="the impedance display runs a SpringDamperCoupling"):
        simulate(setup, MassDamperCoupling(1.0, 50.0), progress=False)


def test_gains_are_checked_by_the_couplings_own_rules_in_the_loop_and_the_simulator():
    from hapticlib.model.device import hbfd
    from hapticlib.sim.simulator import Setup, simulate

    check_pairs(SpringDamperCoupling, [(1.0, 0.0), (0.0, 2.0), (1.0, 0.0)])  # each one a coupling
    with pytest.raises(InputError, match="k_c and b_c cannot both be zero"):
        check_pairs(SpringDamperCoupling, [(1.0, 2.0), (0.0, 0.0)])
    with pytest.raises(InputError, match="m_c must be positive"):
        check_pairs(MassDamperCoupling, [(0.0, 2.0)])
    setup = Setup(device=hbfd(), display="impedance", environment="penalty", duration=0.05)
    with pytest.raises(InputError, match="gains: k_c and b_c cannot both be zero"):
        simulate(setup, np.array([[5e4, 100.0], [0.0, 0.0]]), progress=False)
    with pytest.raises(InputError, match="gains: b_c must be non-negative"):
        simulate(setup, [5e4, -1.0], progress=False)
