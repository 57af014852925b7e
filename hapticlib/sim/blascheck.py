"""numba's BLAS check without :mod:`scipy.linalg`'s package (issue 35, item 3).

The first time numba compiles a function or loads one from its cache, it loads its registries,
and one of them (``numba.np.arraymath``) checks that a BLAS is there by importing
``scipy.linalg.cython_blas`` (``numba.np.linalg.ensure_blas``). That import runs
:mod:`scipy.linalg`'s ``__init__`` first, which imports most of scipy.linalg, scipy's array API
layer and, through it, ``numpy.f2py`` and ``numpy.testing``: about 0.13 s idle, a fifth of the
``simulate`` command's wall time, for two extension modules that load in under 10 ms on their
own and that the simulator's compiled code does not even call.

:func:`preload` loads those two modules (``scipy.linalg.cython_blas`` and
``scipy.linalg.cython_lapack``) by themselves, from scipy's own files, under their own names, so
that numba's import finds them loaded. Nothing of numba's is changed, and numba still checks the
same modules, with the same check of their integer width. The simulator calls it before its
first compiled call (:func:`hapticlib.sim.kernel.configure_cache`, the scenario's start check).

A :mod:`scipy.linalg` imported later in the same process is scipy's whole package, as ever,
found by the same finders: a one-shot finder on :data:`sys.meta_path` asks those after it for
the package and, once its ``__init__`` has run, sets the two modules as its attributes, as its
import would have (``scipy.linalg.cython_blas`` then works as an attribute too).
Where :mod:`scipy.linalg` is already imported, where scipy has no such files, or where anything
here fails, :func:`preload` does nothing and numba's import takes its usual path.
"""

from __future__ import annotations

import contextlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys

__all__ = ["preload", "MODULES"]

#: The modules numba's BLAS and LAPACK checks import.
MODULES = ("cython_blas", "cython_lapack")
_PACKAGE = "scipy.linalg"


def preload() -> bool:
    """Load :data:`MODULES` without running :mod:`scipy.linalg`'s ``__init__``; ``True`` if
    they are loaded this way now (or were by an earlier call), ``False`` where they were left
    to numba's own import (:mod:`scipy.linalg` already imported, or scipy without the files)."""
    names = [f"{_PACKAGE}.{name}" for name in MODULES]
    if _PACKAGE in sys.modules:
        return False
    if all(name in sys.modules for name in names):
        return True
    try:
        import scipy

        folder = os.path.join(os.path.dirname(scipy.__file__), "linalg")
        specs = [importlib.machinery.PathFinder.find_spec(name, [folder]) for name in names]
        if any(spec is None or spec.loader is None for spec in specs):
            return False
        for name, spec in zip(names, specs, strict=True):
            if name in sys.modules:
                continue
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module
            try:
                spec.loader.exec_module(module)
            except BaseException:
                del sys.modules[name]
                raise
    except Exception:  # noqa: BLE001 -- numba's own import then does it the usual way
        return False
    if not any(isinstance(f, _AttachWhenImported) for f in sys.meta_path):
        sys.meta_path.insert(0, _AttachWhenImported())
    return True


class _AttachWhenImported(importlib.abc.MetaPathFinder):
    """When :mod:`scipy.linalg` is imported, import it as the finders after this one would (their
    spec, its loader wrapped) and, once its ``__init__`` has run, set the preloaded modules as
    its attributes; then leave :data:`sys.meta_path`. It changes nothing while the import system
    walks the finders (so none is skipped), and stays until a load succeeds (a spec asked for
    without an import, or a failed import, leaves it for the next)."""

    def find_spec(self, fullname, path, target=None):
        if fullname != _PACKAGE:
            return None
        finders = list(sys.meta_path)
        after = finders[finders.index(self) + 1 :] if self in finders else []
        for finder in after:
            find = getattr(finder, "find_spec", None)
            spec = None if find is None else find(fullname, path, target)
            if spec is not None:
                break
        else:
            return None
        if spec.loader is not None and not isinstance(spec.loader, _Attaching):
            spec.loader = _Attaching(spec.loader, self)
        return spec


class _Attaching(importlib.abc.Loader):
    """``loader``, then the preloaded modules set as attributes of the package it loaded, and
    ``finder`` (the :class:`_AttachWhenImported` that made it) out of :data:`sys.meta_path`."""

    def __init__(self, loader, finder):
        self._loader, self._finder = loader, finder

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        module.__loader__ = module.__spec__.loader = self._loader
        self._loader.exec_module(module)
        for name in MODULES:
            loaded = sys.modules.get(f"{_PACKAGE}.{name}")
            if loaded is not None and not hasattr(module, name):
                setattr(module, name, loaded)
        with contextlib.suppress(ValueError):  # another thread's load may have removed it
            sys.meta_path.remove(self._finder)
