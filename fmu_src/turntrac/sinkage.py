"""Creep sinkage of the sediment under a crawler, paper Eqs (1) and (7), SPEC §3."""

import math

import numpy as np

from .xp import namespace

#: Below this x = t/T the functions use their Taylor series (truncation error < 3e-15 relative).
_SERIES_X = 1e-3


def ground_pressure(W, b, L):
    """Uniform ground pressure of each crawler, p = W/(2bL) (text under Eq 7) [Pa]."""
    return W / (2.0 * b * L)


def kelvin_time(soil, reading=None):
    """Retardation time of the Kelvin unit [s]: T = η̃/Ẽ2 (Eq 1; ≈ 6.4 h for Table 4), or η̃/Ẽ1, the
    exponent printed in Eq (7), for a reading whose ``kelvin`` is "eq7"."""
    if reading is not None and reading.kelvin == "eq7":
        return soil.eta_tilde / soil.E1_tilde
    return soil.eta_tilde / soil.E2_tilde


def contact_time(L, v_c, max_contact_time=np.inf):
    """Time a soil point spends under a crawler, t_c = L/|v_c| [s], bounded by ``max_contact_time``.

    ``inf`` for a crawler at rest unless a bound is given.
    """
    if type(v_c) is float and type(L) is float:  # one operating point (an FMU step): the same, on floats
        return min(L / abs(v_c), max_contact_time) if v_c != 0.0 else max_contact_time
    xp = namespace(L, v_c)
    speed = xp.abs(v_c)
    t = xp.where(speed > 0.0, L / xp.where(speed > 0.0, speed, 1.0), xp.inf)
    return xp.minimum(t, max_contact_time)


def _phi_series(x):
    """φ(x) by its Taylor series to x^5 (for x < _SERIES_X)."""
    return x * x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0)))


def _phi(x):
    """φ(x) = x - 1 + e^(-x) ≥ 0, without cancellation for small x; φ(∞) = ∞."""
    if isinstance(x, (float, int)):  # one number (a fresh soil cell of an FMU step)
        return _phi_series(x) if x < _SERIES_X else x + math.expm1(-x)
    small = x < _SERIES_X
    series = _phi_series(np.where(small, x, 0.0))
    if small.all():
        return series
    with np.errstate(invalid="ignore", over="ignore"):
        direct = x + np.expm1(-x)
    return np.where(small, series, direct)


def creep_compliance(t, soil, reading=None):
    r"""Creep compliance of Eq (1), J(t) = 1/Ẽ1 + (1/Ẽ2)(1 - e^(-t/T)), T = η̃/Ẽ2 [m/Pa].

    (With an as-printed ``reading``, T = η̃/Ẽ1: the integrand of Eq 7 as printed.)

    ``z(σ, t) = σ·J(t)`` is the sinkage of a point loaded by σ for a time t. J(∞) = 1/Ẽ1 + 1/Ẽ2.

    Parameters
    ----------
    t : float or ndarray
        Time under load [s], ≥ 0 (``inf`` allowed).
    soil : SoilParameters
    """
    x = t / kelvin_time(soil, reading)
    return 1.0 / soil.E1_tilde - namespace(x).expm1(-x) / soil.E2_tilde


def mean_sinkage(pressure, t_contact, soil):
    r"""Mean sinkage under a crawler, paper Eq (7) repaired as a time average (consistent reading) [m].

    .. math:: \bar Z = \frac{1}{t}\int_0^t p J(t')\,dt'
              = p\,[1/\tilde E_1 + (1/\tilde E_2)(1 - (T/t)(1 - e^{-t/T}))]

    With uniform speed a point ξ behind the leading end has been loaded for ξ/|v|, so this is also the
    mean over the contact length. Limits: p/Ẽ1 at t → 0, p(1/Ẽ1 + 1/Ẽ2) at t → ∞.

    Parameters
    ----------
    pressure : float or ndarray
        Ground pressure p = W/(2bL) [Pa].
    t_contact : float or ndarray
        Time a soil point spends under the crawler, L/|v| [s] (``inf`` for a crawler at rest).
    soil : SoilParameters
    """
    x = np.asarray(t_contact, dtype=float) / kelvin_time(soil)
    finite = np.isfinite(x) & (x > 0.0)
    xf = np.where(finite, x, 1.0)
    ratio = np.where(finite, _phi(xf) / xf, np.where(x > 0.0, 1.0, 0.0))  # 1 - (1 - e^-x)/x
    return pressure * (1.0 / soil.E1_tilde + ratio / soil.E2_tilde)


def rut_depth(pressure, t_contact, soil, reading=None):
    """Depth of the rut left behind a crawler, z at the trailing end = p·J(t_c) [m] (J of the reading)."""
    return pressure * creep_compliance(t_contact, soil, reading)


def printed_sinkage_integral(pressure, t_contact, soil):
    r"""Paper Eq (7) as printed: Z = ∫₀^t z dt with the printed exponent Ẽ1/η̃ [m·s, used as m].

    .. math:: Z = p\,[t/\tilde E_1 + (1/\tilde E_2)(t - T_1(1 - e^{-t/T_1}))],\quad T_1 = \tilde\eta/\tilde E_1

    It integrates a displacement over time, so its unit is m·s; the paper uses the number as metres
    and so does the as-printed reading. It grows without bound with t: pass a finite ``t_contact``.
    """
    T1 = soil.eta_tilde / soil.E1_tilde
    return pressure * (t_contact / soil.E1_tilde + T1 * _phi(t_contact / T1) / soil.E2_tilde)


def crawler_sinkage(pressure, t_contact, soil, reading):
    """Sinkage Z_c of a crawler in the given reading (the mean sinkage, or Eq 7 as printed)."""
    if reading.sinkage == "mean":
        return mean_sinkage(pressure, t_contact, soil)
    if reading.sinkage == "time_integral":
        return printed_sinkage_integral(pressure, t_contact, soil)
    raise ValueError(f"unknown sinkage reading {reading.sinkage!r}")
