"""One implementation for a single operating point and for whole arrays.

The equations of this package are written against a small namespace of elementary functions. For
plain Python numbers :func:`namespace` returns :data:`SCALAR` (the ``math`` module: about 50 ns a call,
what an FMU step needs); for anything else it returns numpy (vectorised sweeps). Both give the same
numbers (``swap(cond, a, b)``, the pair (a, b) where ``cond`` holds and (b, a) elsewhere, is the one
function numpy lacks): IEEE-754 arithmetic is the same, and the functions used here are correctly rounded or
faithfully rounded in both libraries (the tests compare the two paths).
"""

import math
from types import SimpleNamespace

import numpy as np

_SCALARS = (float, int, bool)


def _where(cond, a, b):
    return a if cond else b


def _swap(cond, a, b):
    return (a, b) if cond else (b, a)


def _np_swap(cond, a, b):
    return np.where(cond, a, b), np.where(cond, b, a)


def _sign(x):
    return 1.0 if x > 0 else (-1.0 if x < 0 else 0.0)


def _clip(x, lo, hi):
    return lo if x < lo else (hi if x > hi else x)


SCALAR = SimpleNamespace(
    where=_where, swap=_swap, sign=_sign, abs=abs, minimum=min, maximum=max, clip=_clip,
    exp=math.exp, expm1=math.expm1, log=math.log, sqrt=math.sqrt, tan=math.tan, arctan=math.atan,
    cos=math.cos, sin=math.sin,
    hypot=math.hypot, isfinite=math.isfinite, inf=math.inf, pi=math.pi,
    logical_and=lambda a, b: a and b, logical_or=lambda a, b: a or b, logical_not=lambda a: not a,
    scalar=True,
)

NUMPY = SimpleNamespace(
    where=np.where, swap=_np_swap, sign=np.sign, abs=np.abs, minimum=np.minimum, maximum=np.maximum, clip=np.clip,
    exp=np.exp, expm1=np.expm1, log=np.log, sqrt=np.sqrt, tan=np.tan, arctan=np.arctan,
    cos=np.cos, sin=np.sin,
    hypot=np.hypot, isfinite=np.isfinite, inf=np.inf, pi=np.pi,
    logical_and=np.logical_and, logical_or=np.logical_or, logical_not=np.logical_not,
    scalar=False,
)


def namespace(*values):
    """:data:`SCALAR` when every value is a plain Python number, else :data:`NUMPY`."""
    for v in values:
        if type(v) not in _SCALARS:
            return NUMPY
    return SCALAR
