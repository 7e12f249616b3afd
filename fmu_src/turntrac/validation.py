"""Range checks that refuse bad input with a message naming the variable, its value and its range."""

import math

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


def range_table(ranges, names=None):
    """Rows (name, lo, hi, lo_open, hi_open, unit) for :func:`check_ranges` from a dict of
    name -> (lo, hi, lo_open, hi_open, unit, ...) such as ``parameters.VEHICLE_RANGES``."""
    return tuple((n, *ranges[n][:5]) for n in (ranges if names is None else names))


def check_ranges(table, values):
    """:func:`check_range` of each float of ``values`` against its row of ``table`` (from
    :func:`range_table`), in one pass: the comparisons are made inline and only a value that fails
    them goes through :func:`check_range`, which raises with the message (NaN fails every comparison;
    an infinite bound is open, so ±inf fails too)."""
    for (name, lo, hi, lo_open, hi_open, unit), x in zip(table, values):
        if not ((x > lo if lo_open or lo == -math.inf else x >= lo) and
                (x < hi if hi_open or hi == math.inf else x <= hi)):
            check_range(name, float(x), lo, hi, lo_open, hi_open, unit)
    return values
