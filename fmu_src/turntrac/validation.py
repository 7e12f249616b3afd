"""Range checks that refuse bad input with a message naming the variable, its value and its range."""

import math
from operator import le as _le

import numpy as np


class InputRangeError(ValueError):
    """A model input or parameter lies outside its valid range."""


def _fmt_range(lo, hi, lo_open, hi_open):
    left = "(" if lo_open else "["
    right = ")" if hi_open else "]"
    return f"{left}{lo:g}, {hi:g}{right}"


def check_range(name, value, lo=-math.inf, hi=math.inf, lo_open=False, hi_open=False, unit=""):
    """Raise :class:`InputRangeError` unless every element of ``value`` is finite and in range.

    The bounds are inclusive unless ``lo_open`` / ``hi_open``. Infinite bounds are always open.
    The message names the variable, the first offending value, the valid range and the unit.
    """
    if type(value) is float:  # fast path for one operating point (an FMU step)
        if math.isfinite(value) and (value > lo if (lo_open or math.isinf(lo)) else value >= lo) and \
                (value < hi if (hi_open or math.isinf(hi)) else value <= hi):
            return value
    arr = np.asarray(value, dtype=float)
    ok = np.isfinite(arr)
    ok &= (arr > lo) if (lo_open or math.isinf(lo)) else (arr >= lo)
    ok &= (arr < hi) if (hi_open or math.isinf(hi)) else (arr <= hi)
    if not np.all(ok):
        bad = float(arr[~ok].flat[0]) if arr.ndim else float(arr)
        rng = _fmt_range(lo, hi, lo_open or math.isinf(lo), hi_open or math.isinf(hi))
        u = f" {unit}" if unit else ""
        raise InputRangeError(f"{name} = {bad!r}{u} is outside its valid range {rng}{u}")
    return value


class RangeTable(tuple):
    """Rows (name, lo, hi, lo_open, hi_open, unit) for :func:`check_ranges`, with their bounds as closed
    float bounds in ``lo`` and ``hi``: an open bound, and an infinite one (always open), moved to the next
    float inwards, so that x > lo is x >= lo' for every float x."""

    def __new__(cls, rows):
        self = super().__new__(cls, (tuple(row) for row in rows))
        self.lo = tuple(math.nextafter(lo, math.inf) if lo_open or lo == -math.inf else lo
                        for _, lo, _, lo_open, _, _ in self)
        self.hi = tuple(math.nextafter(hi, -math.inf) if hi_open or hi == math.inf else hi
                        for _, _, hi, _, hi_open, _ in self)
        return self


def range_table(ranges, names=None):
    """The :class:`RangeTable` of ``names`` (default: all) from a dict of name -> (lo, hi, lo_open,
    hi_open, unit, ...) such as ``parameters.VEHICLE_RANGES``."""
    return RangeTable((n, *ranges[n][:5]) for n in (ranges if names is None else names))


def check_ranges(table, values):
    """:func:`check_range` of each float of ``values`` against its row of ``table`` (a
    :class:`RangeTable`), for one operating point: two C-level passes of <= against the closed bounds
    (NaN fails every comparison), and only when one fails :func:`check_range` row by row, which raises
    with the message of the first value refused."""
    if all(map(_le, table.lo, values)) and all(map(_le, values, table.hi)):
        return values
    for (name, lo, hi, lo_open, hi_open, unit), x in zip(table, values):
        check_range(name, float(x), lo, hi, lo_open, hi_open, unit)
    return values
