"""LAPACK routines (dpbtrf/dpbtrs, dpotrf/dpotrs, dsyevr) from scipy's compiled
wrapper, loaded without the ``scipy.linalg`` package.

``import scipy.linalg`` spends ~0.1 s setting up scipy's array-API layer before a
single routine can be called; a one-threshold or one-locus command needs only the
compiled module behind ``scipy.linalg.lapack`` (~3 ms).  :func:`lapack` loads that
module under its own name and registers it, so a later ``import scipy.linalg``
reuses the same object; when ``scipy.linalg`` is already imported, or the module is
not where it is expected (another scipy layout), it is ``scipy.linalg.lapack``
itself.  Either way the routines are the same f2py wrappers with the same
signatures."""

from __future__ import annotations

import sys
from functools import cache

NAME = "scipy.linalg._flapack"
ROUTINES = ("dpbtrf", "dpbtrs", "dpotrf", "dpotrs", "dsyevr")


def _load_extension():
    """scipy's _flapack extension loaded by its file, or None."""
    import importlib.machinery
    import importlib.util
    import os

    import scipy

    folder = os.path.join(os.path.dirname(scipy.__file__), "linalg")
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = os.path.join(folder, "_flapack" + suffix)
        if os.path.exists(path):
            spec = importlib.util.spec_from_file_location(NAME, path)
            if spec is None or spec.loader is None:
                return None
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            return module
    return None


@cache
def lapack():
    """A module with the LAPACK routines named in :data:`ROUTINES`."""
    module = sys.modules.get(NAME)
    if module is None and "scipy.linalg" not in sys.modules:
        try:
            module = _load_extension()
        except ImportError:
            module = None
        if module is not None and all(hasattr(module, r) for r in ROUTINES):
            sys.modules[NAME] = module
        else:
            module = None
    if module is None:
        from scipy.linalg import lapack as module  # type: ignore[no-redef]
    return module
