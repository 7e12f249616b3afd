"""Turning kinematics of a twin-crawler vehicle, paper Eqs (3)-(5), for every regime of SPEC §2.

Body frame at the shape centre O'': y forward, x lateral. The left crawler runs at ``v_left``, the right
at ``v_right`` (longitudinal ground speeds of the crawler centre lines, lateral offsets ∓B/2).
A left turn (counter-clockwise yaw, ω > 0) has ``v_right > v_left``.

The optional ``xp`` of the functions is the caller's :func:`turntrac.xp.namespace` of the values (one
operating point of an FMU step finds it once).
"""

from .xp import namespace

#: |r'| reported on a straight line (ω = 0), and the largest |r'| ever reported [m].
R_STRAIGHT = 1.0e9
#: |1/r'| reported in a spin turn (v = 0, ω ≠ 0), and the largest |1/r'| ever reported [1/m].
CURVATURE_MAX = 1.0e9


def vehicle_speed(v_left, v_right):
    """Speed v of the shape centre, v = (v_o + v_i)/2 (from Eqs 3-4) [m/s]."""
    return 0.5 * (v_left + v_right)


def yaw_rate(v_left, v_right, B):
    """Yaw rate ω = (v_right - v_left)/B, positive counter-clockwise (left turn), Eq (5) [rad/s]."""
    return (v_right - v_left) / B


def turn_radius(v, omega, xp=None):
    r"""Signed turning radius r' = v/ω, Eq (5) [m].

    Positive when the turn centre lies to the left of the vehicle (a forward left turn), negative to
    the right; 0 in a spin turn (v = 0); ``+R_STRAIGHT`` on a straight line (ω = 0), and never larger
    in magnitude than ``R_STRAIGHT``.
    """
    xp = namespace(v, omega) if xp is None else xp
    big = xp.abs(v) >= R_STRAIGHT * xp.abs(omega)  # |r'| >= R_STRAIGHT, including ω = 0
    sign = xp.where((v < 0.0) != (omega < 0.0), -1.0, 1.0)  # the sign of v·ω (+1 when either is 0)
    r = xp.where(big, sign * R_STRAIGHT, v / xp.where(big, 1.0, omega))
    return xp.where(omega == 0.0, R_STRAIGHT, r)


def curvature(v, omega, xp=None):
    """Signed path curvature 1/r' = ω/v [1/m]: 0 on a straight line, ±CURVATURE_MAX in a spin turn."""
    xp = namespace(v, omega) if xp is None else xp
    big = xp.abs(omega) >= CURVATURE_MAX * xp.abs(v)  # includes v = 0
    sign = xp.where((v < 0.0) != (omega < 0.0), -1.0, 1.0)  # the sign of v·ω (+1 when either is 0)
    k = xp.where(big, sign * CURVATURE_MAX, omega / xp.where(big, 1.0, v))
    return xp.where(omega == 0.0, 0.0, k)


def left_is_inner(r_turn, omega, xp=None):
    """True where the left crawler is the inner one (nearer the turn centre).

    The crawler nearer the centre is the slower one (|v_c| = |ω|·distance). On a straight line the
    left crawler is called inner (both are equal); in a spin turn the one that runs backwards when
    the vehicle yaws counter-clockwise (the left one for ω > 0).
    """
    xp = namespace(r_turn, omega) if xp is None else xp
    return xp.where(r_turn != 0.0, r_turn > 0.0, omega >= 0.0)
