"""Issue 35, item 3: numba's BLAS check finds scipy's BLAS modules without scipy.linalg's
package (:mod:`hapticlib.sim.blascheck`), and nothing else changes: the simulation, a later
``import scipy.linalg``, numba's own BLAS calls. Each case runs in a fresh interpreter (what is
checked is what it has imported); nothing here times anything."""

import textwrap

import pytest
from helpers import run_python

#: A scenario's trial as the simulate command runs it, then what the interpreter has imported.
SIMULATE = textwrap.dedent("""
    import sys
    from hapticlib.io.scenario import load_scenario, LOGGED
    from hapticlib.sim.simulator import simulate
    from hapticlib.sim.verdict import stability_verdict
    sc = load_scenario('data/scenarios/impedance_penalty_release.toml')
    result = simulate(sc.setup, sc.gains, progress=False, channels=LOGGED)
    v = stability_verdict(result, after=sc.verdict_after, window=sc.verdict_window)
    print('scipy.linalg' in sys.modules, 'scipy.signal' in sys.modules,
          'scipy.linalg.cython_blas' in sys.modules, 'scipy.linalg.cython_lapack' in sys.modules)
""")


def test_a_trial_runs_without_importing_scipy_linalg():
    res = run_python(["-c", SIMULATE])
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "False", "True", "True"], res.stdout


#: After the preload: scipy.linalg imported in full, its modules as attributes, numba's BLAS
#: (np.dot on matrices, a LAPACK solve) compiled and right.
LATER = textwrap.dedent("""
    import sys
    import numpy as np
    from hapticlib.sim import blascheck
    assert blascheck.preload() and blascheck.preload()
    import numba
    blas = sys.modules['scipy.linalg.cython_blas']

    @numba.njit
    def f(a, b):
        return np.dot(a, b), np.linalg.solve(a, b)

    a = np.array([[2.0, 1.0], [1.0, 3.0]])
    b = np.array([[1.0, 0.0], [0.0, 1.0]])
    prod, sol = f(a, b)
    assert np.array_equal(prod, a) and np.allclose(sol @ a, b, rtol=0, atol=1e-15)
    import scipy.linalg
    import scipy.linalg.cython_blas
    from scipy.linalg import cython_lapack
    assert scipy.linalg.cython_blas is blas, scipy.linalg.cython_blas
    assert cython_lapack is sys.modules['scipy.linalg.cython_lapack']
    assert scipy.linalg.cython_blas.__name__ == 'scipy.linalg.cython_blas'
    assert scipy.linalg.__spec__.loader is not None and hasattr(scipy.linalg, 'solve')
    assert np.allclose(scipy.linalg.solve(a, b) @ a, b, rtol=0, atol=1e-15)
    assert not any(type(f).__module__ == blascheck.__name__ for f in sys.meta_path)
    print('ok')
""")


def test_scipy_linalg_imported_later_is_the_whole_package_and_numba_blas_works():
    res = run_python(["-c", LATER])
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"


def test_nothing_is_preloaded_where_scipy_linalg_is_already_imported():
    code = (
        "import sys, scipy.linalg; from hapticlib.sim import blascheck; "
        "print(blascheck.preload(), len(sys.meta_path))"
    )
    before = run_python(["-c", "import sys, scipy.linalg; print(len(sys.meta_path))"])
    res = run_python(["-c", code])
    assert res.returncode == 0, res.stderr
    flag, finders = res.stdout.split()
    assert flag == "False" and finders == before.stdout.strip()


def test_without_the_files_numba_takes_its_usual_path():
    """Where scipy has no such files (another layout), nothing is loaded, and numba's own import
    of scipy.linalg then does the check."""
    code = textwrap.dedent("""
        import sys, importlib.machinery
        from hapticlib.sim import blascheck
        importlib.machinery.PathFinder.find_spec = classmethod(lambda cls, *a, **k: None)
        print(blascheck.preload(), 'scipy.linalg.cython_blas' in sys.modules)
    """)
    res = run_python(["-c", code])
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "False"]


#: The finder's edge cases (an independent review found them in its first version): a spec asked
#: for before the import, a failed import retried, another finder after it that must be asked.
EDGES = textwrap.dedent("""
    import sys, importlib.util, importlib.abc
    from hapticlib.sim import blascheck
    case = sys.argv[1]
    assert blascheck.preload()
    ours = lambda: [f for f in sys.meta_path if type(f).__module__ == blascheck.__name__]
    if case == 'find_spec first':
        assert importlib.util.find_spec('scipy.linalg') is not None
        assert ours(), 'a spec asked for without an import leaves the finder'
    elif case == 'failed then retried':
        sys.modules['scipy.linalg._fblas'] = None  # the package's own import fails
        try:
            import scipy.linalg
        except ImportError:
            pass
        else:
            raise AssertionError('the import should have failed')
        del sys.modules['scipy.linalg._fblas']
        assert ours(), 'a failed import leaves the finder'
    elif case == 'a finder after it':
        class Counting(importlib.abc.MetaPathFinder):
            calls = 0
            def find_spec(self, name, path, target=None):
                if name == 'scipy.linalg':
                    Counting.calls += 1
                return None
        sys.meta_path.insert(1, Counting())
    import scipy.linalg
    assert scipy.linalg.cython_blas is sys.modules['scipy.linalg.cython_blas']
    assert scipy.linalg.cython_lapack is sys.modules['scipy.linalg.cython_lapack']
    assert not ours(), 'the finder leaves once the package is loaded'
    if case == 'a finder after it':
        assert Counting.calls == 1, Counting.calls  # asked once, by ours, and not skipped
    print('ok')
""")


@pytest.mark.parametrize("case", ["find_spec first", "failed then retried", "a finder after it"])
def test_the_finder_keeps_the_import_systems_order_and_outlasts_a_failure(case):
    res = run_python(["-c", EDGES, case])
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"
