"""The LAPACK loader (numerics.lapack): the same compiled routines as
scipy.linalg.lapack, with or without the scipy.linalg package imported first."""

import subprocess
import sys

import numpy as np
import pytest

from flowthreshold.numerics import lapack


def _run(code: str) -> list[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()


def test_loaded_without_the_package_and_shared_with_it_afterwards():
    out = _run("import sys\nfrom flowthreshold.numerics.lapack import lapack\nm = lapack()\n"
               "print('scipy.linalg' in sys.modules)\nimport numpy as np, scipy.linalg\n"
               "print(scipy.linalg.lapack.dpbtrf is m.dpbtrf, sys.modules['scipy.linalg._flapack'] is m)\n"
               "ab = np.array([[4.0, 5, 6], [1, 1, 0]])\n"
               "c = scipy.linalg.cholesky_banded(ab, lower=True)\nprint(abs(c[0, 0] - 2.0) < 1e-15)")
    assert out == ["False", "True", "True", "True"]


def test_after_the_package_it_is_the_package_routines():
    out = _run("import scipy.linalg\nfrom flowthreshold.numerics.lapack import lapack\n"
               "print(lapack().dpbtrf is scipy.linalg.lapack.dpbtrf, lapack().dsyevr is scipy.linalg.lapack.dsyevr)")
    assert out == ["True", "True"]


@pytest.mark.parametrize("name", lapack.ROUTINES)
def test_every_routine_is_there(name):
    assert callable(getattr(lapack.lapack(), name))


def test_a_banded_factor_solves_a_tridiagonal_system():
    n = 50
    ab = np.zeros((2, n))
    ab[0] = 2.0 + np.arange(n) / n
    ab[1, :-1] = -1.0
    L = lapack.lapack()
    cb, info = L.dpbtrf(ab, lower=1)
    b = np.linspace(-1, 1, n)
    x = L.dpbtrs(cb, b, lower=1)[0]
    A = np.diag(ab[0]) + np.diag(ab[1, :-1], -1) + np.diag(ab[1, :-1], 1)
    assert info == 0 and np.max(np.abs(A @ x - b)) < 1e-13
