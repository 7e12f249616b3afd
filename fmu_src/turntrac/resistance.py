"""Resistances of a crawler on the sediment: pushing resistance, Eq (6), and motion resistance from the
compression-shear coupling law, Eqs (2) and (8), SPEC §4-§5."""

import math

import numpy as np

from .sinkage import kelvin_time
from .xp import namespace

#: Smallest crawler speed used in the consistent motion resistance [m/s]. Below it the capped
#: resistance b·τ_max·L is reached to within about 1e-7 relative; at exactly 0 the crawler does not
#: move and contributes no resistance.
U_MIN = 1e-9

_SERIES_X = 1.0   # g(m, x) by its power series for x ≤ this, by Γ(m)·P(m, x) above
_P_ONE_X = 200.0  # P(m, x) = 1 to double precision for x above this (m ≤ 10)
_NEWTON_ITERATIONS = 60


def pushing_resistance(sinkage, soil):
    """Pushing (bulldozing) resistance on a crawler's side faces per metre of crawler, Eq (6) [N/m].

    F_T = a_T·Z + c_T (Eq 6 read with kN/m and Z in m, SPEC §1).

    Parameters
    ----------
    sinkage : float or ndarray
        Crawler sinkage Z [m] (in the as-printed reading the Eq 7 number, used as metres).
    soil : SoilParameters
    """
    return soil.a_T * sinkage + soil.c_T


def shear_strength(pressure, soil):
    """Mohr-Coulomb strength of the sediment under the crawler, τ_max = c + p·tanφ [Pa]."""
    return soil.c + pressure * namespace(soil.phi).tan(soil.phi)


def shear_stress(s, t, z, soil, out=None):
    r"""Compression-shear coupling law, paper Eq (2) [Pa].

    .. math:: \tau = E_1 s + E_2 t^{-M_1} s^2 + (E_3 t^{-M_2} + E_4 t^{-M_1})\,s z
              = \big(E_1 + (E_2 s + E_4 z)\,t^{-M_1} + E_3 z\,t^{-M_2}\big)\,s

    Parameters
    ----------
    s : float or ndarray
        Shear displacement [m].
    t : float or ndarray
        Time under load [s], entering as t/(1 s) (SPEC §1).
    z : float or ndarray
        Sinkage [m].
    soil : SoilParameters
    out : (ndarray, ndarray, ndarray), optional
        Three work arrays of the broadcast shape (the soil cells reuse theirs every step); τ is returned
        in the first. Without them τ is a new array (0-d for scalars).
    """
    if out is None:
        s = np.asarray(s, dtype=float)
        t = np.asarray(t, dtype=float)
        shape = np.broadcast_shapes(s.shape, t.shape, np.shape(z))
        out = (np.empty(shape), np.empty(shape), np.empty(shape))
    tau, tb, tc = out
    # τ = s (E1 + E2 t^-M1 s + z (E4 t^-M1 + E3 t^-M2)): eleven calls into numpy and no temporary array
    np.power(t, -soil.M2, tb)
    tb *= soil.E3
    np.power(t, -soil.M1, tau)
    np.multiply(tau, soil.E4, tc)
    tc += tb
    tc *= z
    tau *= s
    tau *= soil.E2
    tau += tc
    tau += soil.E1
    tau *= s
    return tau


def motion_resistance_constant_sinkage(b, L, u, Z, soil):
    r"""Motion resistance of Eq (8) with constant Z_x and t = s/u, closed form [N].

    .. math:: R/b = E_1 L^2/2 + \frac{E_2 L^{3+\alpha}}{(3+\alpha)u^\alpha}
              + Z\Big[\frac{E_3 L^{2+\beta}}{(2+\beta)u^\beta} + \frac{E_4 L^{2+\alpha}}{(2+\alpha)u^\alpha}\Big],
              \quad \alpha = -M_1,\ \beta = -M_2

    This is the as-printed reading's Eq (8) (u the vehicle speed, Z the Eq 7 value, no cap).

    Parameters
    ----------
    b, L : float or ndarray
        Crawler width and contact length [m].
    u : float or ndarray
        Speed in t = s/u [m/s], > 0.
    Z : float or ndarray
        Sinkage Z_x [m].
    soil : SoilParameters
    """
    alpha, beta = -soil.M1, -soil.M2
    ta = (L / u) ** alpha  # t^α at s = L
    tb = (L / u) ** beta
    per_width = (soil.E1 * L * L / 2.0 + soil.E2 * ta * L ** 3 / (3.0 + alpha)
                 + Z * (soil.E3 * tb * L * L / (2.0 + beta) + soil.E4 * ta * L * L / (2.0 + alpha)))
    return b * per_width


# --- consistent reading: local sinkage p·J(s/u) under each point, τ capped at c + p tanφ -------------

def _gamma(m):
    """Γ(m) element-wise (standard library; m takes few distinct values)."""
    m = np.asarray(m, dtype=float)
    return np.frompyfunc(math.gamma, 1, 1)(m).astype(float)


def _g_over_xm(m, x):
    r"""h(m, x) = g(m, x)/x^m with g(m, x) = ∫₀^x y^(m-1)(1 - e^(-y)) dy = x^m/m - γ(m, x).

    Power series Σ_{n≥1} (-1)^(n+1) x^n/(n!(m+n)) for x ≤ 1; x^-m (x^m/m - Γ(m)P(m, x)) above, with
    the regularised lower incomplete gamma P from its positive series. h(m, ∞) = 1/m.
    """
    m, x = np.broadcast_arrays(np.asarray(m, dtype=float), np.asarray(x, dtype=float))
    out = np.empty(m.shape)
    small = x <= _SERIES_X
    if np.any(small):
        ms, xs = m[small], x[small]
        term = np.ones_like(xs)
        total = np.zeros_like(xs)
        xmax = float(xs.max())
        for n in range(1, 60):
            term = term * (-xs) / n  # (-x)^n / n!
            total -= term / (ms + n)
            if xmax ** n / math.factorial(n) < 1e-18:
                break
        out[small] = total
    big = ~small
    if np.any(big):
        mb, xb = m[big], x[big]
        P = np.ones_like(xb)
        mid = xb <= _P_ONE_X
        if np.any(mid):
            mm, xm = mb[mid], xb[mid]
            # P(m, x) = x^m e^-x / Γ(m+1) · Σ_n x^n / ((m+1)...(m+n))
            term = np.ones_like(xm)
            total = np.ones_like(xm)
            for n in range(1, 600):
                term = term * xm / (mm + n)
                total += term
                if np.all(term < 1e-17 * total):
                    break
            P[mid] = np.exp(mm * np.log(xm) - xm - np.log(_gamma(mm + 1.0))) * total
        with np.errstate(over="ignore"):
            out[big] = 1.0 / mb - _gamma(mb) * P * np.exp(-mb * np.log(xb))
    return out


def _consistent_profile(s, u, pressure, soil):
    """τ(s) and dτ/ds along the crawler for the consistent reading (t = s/u, z = p·J(s/u))."""
    alpha, beta = -soil.M1, -soil.M2
    T = kelvin_time(soil)
    a = u * T
    e = np.exp(-s / a)
    z = pressure * (1.0 / soil.E1_tilde + (1.0 - e) / soil.E2_tilde)
    dz = pressure * e / (soil.E2_tilde * a)
    ta = (s / u) ** alpha
    tb = (s / u) ** beta
    tau = soil.E1 * s + soil.E2 * ta * s * s + (soil.E3 * tb + soil.E4 * ta) * s * z
    dtau = (soil.E1 + (2.0 + alpha) * soil.E2 * ta * s
            + soil.E3 * tb * ((1.0 + beta) * z + s * dz)
            + soil.E4 * ta * ((1.0 + alpha) * z + s * dz))
    return tau, dtau


def _consistent_integral(S, u, pressure, soil):
    r"""∫₀^S τ(s, s/u, p·J(s/u)) ds in closed form [Pa·m].

    With J = 1/Ẽ1 + (1/Ẽ2)(1 - e^(-s/(uT))) the Kelvin part gives ∫ s^k (1 - e^(-s/a)) ds =
    a^(k+1) g(k+1, S/a), a = uT, g the complement of the lower incomplete gamma function.
    """
    alpha, beta = -soil.M1, -soil.M2
    T = kelvin_time(soil)
    ta = (S / u) ** alpha
    tb = (S / u) ** beta
    z_inst = pressure / soil.E1_tilde
    x = S / (u * T)
    S2 = S * S
    kelvin = (soil.E3 * tb * S2 * _g_over_xm(2.0 + beta, x)
              + soil.E4 * ta * S2 * _g_over_xm(2.0 + alpha, x))
    return (soil.E1 * S2 / 2.0 + soil.E2 * ta * S2 * S / (3.0 + alpha)
            + z_inst * (soil.E3 * tb * S2 / (2.0 + beta) + soil.E4 * ta * S2 / (2.0 + alpha))
            + pressure / soil.E2_tilde * kelvin)


def cap_onset(L, u, pressure, soil):
    """Shear displacement s* at which τ reaches the Mohr-Coulomb strength (L where it never does) [m].

    τ(s) increases with s, and ln τ is convex in ln s (a sum of powers), so Newton's method on
    ln τ(s) = ln τ_max in ln s, started at s = L, decreases monotonically to the root.
    """
    L, u, pressure = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (L, u, pressure)))
    shape = L.shape
    tau_max = np.broadcast_to(shear_strength(pressure, soil), shape).ravel()
    L, u, pressure = L.ravel(), u.ravel(), pressure.ravel()
    tau_L, _ = _consistent_profile(L, u, pressure, soil)
    s = L.copy()
    capped = np.broadcast_to(tau_L > tau_max, L.shape)
    if np.any(capped):
        sub_soil = _subset_soil(soil, capped, shape)
        sc, uc, pc = L[capped], u[capped], pressure[capped]
        log_tm = np.log(tau_max[capped])
        for _ in range(_NEWTON_ITERATIONS):
            tau, dtau = _consistent_profile(sc, uc, pc, sub_soil)
            step = (np.log(tau) - log_tm) * tau / (sc * dtau)
            sc = sc * np.exp(-step)
            if np.max(np.abs(step)) < 1e-13:
                break
        s[capped] = sc
    return s.reshape(shape)


def _subset_soil(soil, mask, shape):
    """The soil parameters at the points ``mask`` (flat) of a broadcast shape; scalars stay scalars."""
    changes = {}
    for name, value in soil.__dict__.items():
        if np.ndim(value):
            changes[name] = np.broadcast_to(value, shape).ravel()[mask]
    return soil.replace(**changes) if changes else soil


def motion_resistance_local_sinkage(b, L, u, pressure, soil):
    r"""Motion resistance of Eq (8) with the local sinkage and the Mohr-Coulomb cap (consistent) [N].

    R = b ∫₀^L min(τ(s, s/u, p·J(s/u)), τ_max) ds = b [∫₀^{s*} τ ds + τ_max (L - s*)],
    τ_max = c + p tanφ, τ(s*) = τ_max (s* = L where the cap is not reached).

    Parameters
    ----------
    b, L : float or ndarray
        Crawler width and contact length [m].
    u : float or ndarray
        Crawler ground speed |v_c| [m/s]; values below ``U_MIN`` are raised to it.
    pressure : float or ndarray
        Ground pressure p [Pa].
    soil : SoilParameters
    """
    u = np.maximum(np.abs(np.asarray(u, dtype=float)), U_MIN)
    L, u, pressure = np.broadcast_arrays(np.asarray(L, dtype=float), u, np.asarray(pressure, dtype=float))
    s_star = cap_onset(L, u, pressure, soil)
    tau_max = shear_strength(pressure, soil)
    return b * (_consistent_integral(s_star, u, pressure, soil) + tau_max * (L - s_star))
