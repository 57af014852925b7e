"""The exact loop's radii of many maps at once (:func:`hapticlib.verify.radius._radii`) are
those of each map alone, bit for bit: the maps are grouped by the translations they keep and
each group's eigenvalues computed in one call (issue 35, item 2), so a batch whose members keep
different translations must still give every member its own answer."""

import numpy as np
import pytest

from hapticlib.design.couplings import SpringDamperCoupling
from hapticlib.model.device import hbfd
from hapticlib.verify.loop import loop_matrices, loop_radius, translations
from hapticlib.verify.radius import _groups, _radii


def _batch(environment: str, **env):
    """Maps of grasps with and without a spring (kept translation or not), and an object with
    and without its own spring: several patterns of kept translations in one batch."""
    d = hbfd()
    mass = np.array([0.0, 2.0, 0.5, 3.0, 0.0, 10.0])
    damping = np.array([0.0, 60.0, 3.0, 0.0, 30.0, 1000.0])
    stiffness = np.array([0.0, 3e3, 0.0, 1e5, 1e2, 0.0])
    A = loop_matrices(
        d, "impedance", environment, SpringDamperCoupling(5e4, 100.0),
        mass=mass, damping=damping, stiffness=stiffness, **env,
    )  # fmt: skip
    return A, np.atleast_2d(translations(d, "impedance", environment))


@pytest.mark.parametrize(
    "environment, env",
    [
        ("free_penalty", {}),
        ("free_constraint", {}),
        ("wall", {"k_wall": 1e4}),
        ("object", {"m_e": 0.5, "k_o": np.array([0.0, 1e4, 0.0, 1e3, 1e5, 0.0])}),
    ],
)
def test_a_mixed_batch_gives_each_map_its_own_radius(environment, env):
    A, t = _batch(environment, **env)
    groups = _groups(A, t)
    (radius, count), (again, _) = _radii([(A, t), (A[::-1], t)])
    for i in range(A.shape[0]):
        r_i, c_i = loop_radius(A[i], t)
        assert radius[i] == r_i and count[i] == c_i, (i, radius[i], r_i)
        assert again[A.shape[0] - 1 - i] == r_i
    members = np.sort(
        np.concatenate([np.arange(A.shape[0]) if g[0] is None else g[0] for g in groups])
    )
    assert np.array_equal(members, np.arange(A.shape[0]))  # every map in exactly one group


def test_the_batches_here_do_mix_patterns():
    """The cases above are not all of one pattern (else they would test one call)."""
    A, t = _batch("free_penalty")
    assert len(_groups(A, t)) >= 2
