"""Ground forces on the coupled vehicle (SPEC §11): crawler thrust, motion resistance and the lateral
pushing resistance as functions of the body's velocities, for the vehicle-dynamics coupling.

Body frame at the shape centre O'': x lateral (to the right), y forward; ω counter-clockwise. Crawler k
lies at x_k = ∓B/2 (left, right) and has the ground speed u_k = u + ω x_k; a point (x_k, y) of its
contact patch slides sideways at w - ω y. Per metre of crawler the pushing resistance F_T,k (Eq 6)
opposes that sliding: f_x = -F_T,k sat((w - ω y)/ε) (a regularised Coulomb law; ε in m/s, documented
in the README). The thrust T_k follows the belt speed: an *ideal* stiff law k_s (b_k - u_k) that makes
the vehicle follow the commanded kinematics, or Janosi-Hanamoto, limited by the sediment's strength.
With sat -> sign these forces give rows 1-3 of Eq (11) in the consistent reading in steady state.
"""

import math

from .sinkage import _phi

IDEAL, JANOSI = 1, 2


def _sat_and_slope(x):
    """(sat(x), sat'(x)): x clipped to [-1, 1] and its slope (1 inside, 0 outside and at the kinks)."""
    if -1.0 < x < 1.0:
        return x, 1.0
    return (-1.0 if x < -1.0 else (1.0 if x > 1.0 else x)), 0.0


def sat(x):
    """Saturation: x clipped to [-1, 1] (the regularised sign)."""
    return _sat_and_slope(x)[0]


def thrust_ideal(belt, u, k_s):
    """Ideal stiff thrust law T = k_s (b - u) [N]: the crawler follows its belt speed b [m/s]."""
    return k_s * (belt - u)


def thrust_janosi(belt, u, T_max, L, K, v_eps):
    r"""Janosi-Hanamoto thrust of a crawler [N], SPEC §11 and §12.

    .. math:: T = T_{max}\,\mathrm{sign}(i)\,\Big(1 - \frac{K}{|i| L}\big(1 - e^{-|i| L/K}\big)\Big),
              \quad i = \frac{b - u}{\max(|b|, |u|, v_\epsilon)}

    T_max = A c + W_k tanφ is the most the sediment carries; i is the slip (driving: 1 - u/b; skidding:
    b/u - 1), with the speed floor ``v_eps`` [m/s] so that a belt at rest on moving ground brakes
    smoothly. K is the shear deformation modulus [m].
    """
    ref = max(abs(belt), abs(u), v_eps)
    i = (belt - u) / ref
    if i == 0.0:
        return 0.0
    x = abs(i) * L / K
    return math.copysign(T_max * _phi(x) / x, i)  # φ(x)/x = 1 - (1 - e^-x)/x


def sat_integrals(w, omega, L, eps):
    """Integrals over y ∈ [-L/2, L/2] of the regularised sliding law, g = (w - ω y)/ε, in closed form.

    Returns (∫ sat(g) dy, ∫ y sat(g) dy, ∂/∂w and ∂/∂ω of both): the interval is split where g = ±1;
    in each piece sat(g) is linear or constant in y, and the integrals are polynomials. The derivatives
    come from the linear piece alone (sat' = 1 there): ∂sat/∂w = 1/ε, ∂sat/∂ω = -y/ε.
    """
    hi = 0.5 * L
    lo = -hi
    if omega != 0.0:
        # the cuts where g = +1 and g = -1, in increasing order, clipped to the interval (a cut outside
        # it leaves an empty piece, skipped below)
        c1, c2 = (w - eps) / omega, (w + eps) / omega
        if c2 < c1:
            c1, c2 = c2, c1
        c1 = lo if c1 < lo else (hi if c1 > hi else c1)
        c2 = lo if c2 < lo else (hi if c2 > hi else c2)
        pieces = ((lo, c1), (c1, c2), (c2, hi))
    else:
        pieces = ((lo, hi),)
    i0 = i1 = 0.0
    m0 = m1 = m2 = 0.0  # ∫ 1, y, y² over the linear piece
    for a, b in pieces:
        if b <= a:
            continue
        g_mid = (w - omega * 0.5 * (a + b)) / eps
        if -1.0 < g_mid < 1.0:  # linear piece: sat = (w - ω y)/ε
            p0, p1, p2 = b - a, (b * b - a * a) / 2.0, (b ** 3 - a ** 3) / 3.0
            i0 += (w * p0 - omega * p1) / eps
            i1 += (w * p1 - omega * p2) / eps
            m0, m1, m2 = m0 + p0, m1 + p1, m2 + p2
        elif g_mid > 0:
            i0 += b - a
            i1 += (b * b - a * a) / 2.0
        else:
            i0 -= b - a
            i1 -= (b * b - a * a) / 2.0
    return i0, i1, (m0 / eps, -m1 / eps), (m1 / eps, -m2 / eps)


def thrust_slope(thrust, u_k, eps_speed, rel_step=1e-7):
    """dT/du_k of a thrust law ``thrust(u_k)`` by a central difference [N·s/m]."""
    h = rel_step * max(abs(u_k), eps_speed, 1e-3)
    return (thrust(u_k + h) - thrust(u_k - h)) / (2.0 * h)


def ground_forces(u, w, omega, thrust_left, thrust_right, B, L, F_T_left, F_T_right, R_left, R_right,
                  eps_slide, eps_speed, slopes=None, jacobian=True):
    """Forces of both crawlers on the vehicle for body velocities (u, w, ω), and their Jacobian.

    ``thrust_left(u_k)``, ``thrust_right(u_k)`` are the thrust laws of the crawlers against their own
    ground speed (the belt speed is inside them); R_… are the magnitudes of the motion resistance,
    applied against the crawler's motion as -R sat(u_k/eps_speed). ``slopes`` = (dT_left/du_k,
    dT_right/du_k) when the thrust laws are linear with known slopes (:func:`linearised_thrust`);
    without it (None) the slopes are central differences of the laws (:func:`thrust_slope`). Returns

    * per crawler (left, right): thrust, resistance force (forward positive), lateral force (x
      positive), yaw moment of the lateral force about O'', and the thrust's slope dT/du_k;
    * the totals (Fx, Fy, Mz) at O'';
    * the Jacobian ∂(Fx, Fy, Mz)/∂(u, w, ω) at fixed F_T, R (analytic; the thrust law's slope as
      given or by a central difference), with which the vehicle integrates the stiff ground forces
      implicitly; rows Fx, Fy, Mz (lists), columns u, w, ω; None unless ``jacobian``.
    """
    i0, i1, (di0_w, di0_om), (di1_w, di1_om) = sat_integrals(w, omega, L, eps_slide)  # the same for both
    # crawler k at x_k = ∓B/2 has the ground speed u_k = u + ω x_k
    x_l, x_r = -0.5 * B, 0.5 * B
    u_l, u_r = u + omega * x_l, u + omega * x_r
    T_l, T_r = thrust_left(u_l), thrust_right(u_r)
    if slopes is None:
        dT_l, dT_r = thrust_slope(thrust_left, u_l, eps_speed), thrust_slope(thrust_right, u_r, eps_speed)
    else:
        dT_l, dT_r = slopes
    s_l, ds_l = _sat_and_slope(u_l / eps_speed)
    s_r, ds_r = _sat_and_slope(u_r / eps_speed)
    res_l, res_r = -R_left * s_l, -R_right * s_r
    # lateral force and its moment about O'' (the moment of f_x = -F_T sat at (x_k, y) is -y f_x)
    f_l, f_r = -F_T_left * i0, -F_T_right * i0
    m_l, m_r = F_T_left * i1, F_T_right * i1
    # longitudinal slope of each crawler's force in its ground speed
    k_l = dT_l - R_left * ds_l / eps_speed
    k_r = dT_r - R_right * ds_r / eps_speed
    long_l, long_r = T_l + res_l, T_r + res_r
    J = None
    if jacobian:
        J = [[0.0, -F_T_left * di0_w - F_T_right * di0_w, -F_T_left * di0_om - F_T_right * di0_om],
             [k_l + k_r, 0.0, k_l * x_l + k_r * x_r],
             [x_l * k_l + x_r * k_r, F_T_left * di1_w + F_T_right * di1_w,
              x_l * x_l * k_l + F_T_left * di1_om + x_r * x_r * k_r + F_T_right * di1_om]]
    return ([(T_l, res_l, f_l, m_l, dT_l), (T_r, res_r, f_r, m_r, dT_r)],
            (f_l + f_r, long_l + long_r, (x_l * long_l + m_l) + (x_r * long_r + m_r)), J)


def linearised_thrust(T0, slope, u_lin):
    """The thrust law as the vehicle sees it across a step: T0 + slope (u_k - u_lin) [N]."""
    return lambda u_k: T0 + slope * (u_k - u_lin)
