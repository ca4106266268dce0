"""One elementwise vocabulary for Python floats (``math``) and arrays (``numpy``).

A closed-form iteration written against :func:`ops_for` runs on a scalar at
``math``'s cost (~0.05 us a call, against ~1 us for a numpy ufunc on a float) and
vectorised on arrays, from one body of code."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

MATH = SimpleNamespace(
    sqrt=math.sqrt, atan=math.atan, log=math.log, sinh=math.sinh, cosh=math.cosh,
    cbrt=lambda x: math.copysign(abs(x) ** (1.0 / 3.0), x), abs=abs,
    maximum=max, minimum=min, where=lambda c, a, b: a if c else b, all=bool,
)
NUMPY = SimpleNamespace(
    sqrt=np.sqrt, atan=np.arctan, log=np.log, sinh=np.sinh, cosh=np.cosh,
    cbrt=np.cbrt, abs=np.abs,
    maximum=np.maximum, minimum=np.minimum, where=np.where, all=np.all,
)


def ops_for(*values):
    """MATH when every value is a Python or numpy float scalar, else NUMPY."""
    return MATH if all(isinstance(v, (float, int)) and not isinstance(v, bool) for v in values) else NUMPY
