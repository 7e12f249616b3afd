"""Centrifugal force on the vehicle at its centroid, paper Eqs (9)-(10), SPEC §6."""

from .xp import namespace


def centrifugal_components(mass, v, omega, r_turn, S0, s0, reading, xp=None):
    r"""Lateral and longitudinal components (F_cx, F_cy) of the centrifugal force [N].

    F_cx ≥ 0 points away from the turn centre (the lateral resistance must balance it); F_cy > 0
    points rearward (the crawlers must overcome it).

    * consistent ("kinematic"): the centroid, S0 behind the shape centre, circles the turn centre,
      which lies s0 ahead of the shape centre: F_cx = m ω² r' = m|ω v|, F_cy = m ω² (S0 + s0).
    * as printed: F_c = m v²/r, r = √(r'² + S0²), θ = arctan √(S0/r'), F_cx = F_c cos θ,
      F_cy = F_c sin θ (Eqs 9-10; |r'| and |S0| are used, and θ takes the sign of S0).

    Parameters
    ----------
    mass : float or ndarray
        Vehicle mass m [kg] (W/g by default).
    v, omega : float or ndarray
        Speed of the shape centre [m/s] and yaw rate [rad/s].
    r_turn : float or ndarray
        Signed turning radius r' [m].
    S0 : float or ndarray
        Distance of the centroid behind the shape centre [m].
    s0 : float or ndarray
        Forward shift of the crawlers' poles [m] (only the consistent reading uses it).
    reading : Reading
    xp : namespace, optional
        The caller's :func:`turntrac.xp.namespace` of these values (saves finding it again).
    """
    xp = namespace(mass, v, omega, r_turn, S0, s0) if xp is None else xp
    if reading.centrifugal == "kinematic":
        return mass * xp.abs(omega * v), mass * omega * omega * (S0 + s0)
    if reading.centrifugal == "printed":
        r_abs = xp.abs(r_turn)
        r = xp.hypot(r_abs, S0)
        # m v²/r = m |v ω| r'/r, exactly 0 on a straight line (ω = 0) and in a spin turn (v = 0)
        F_c = xp.where(r > 0.0, mass * xp.abs(v * omega) * r_abs / xp.where(r > 0.0, r, 1.0), 0.0)
        spin = r_abs == 0.0
        theta = xp.where(spin, xp.sign(S0) * xp.pi / 2,
                         xp.sign(S0) * xp.arctan(xp.sqrt(xp.abs(S0) / xp.where(spin, 1.0, r_abs))))
        return F_c * xp.cos(theta), F_c * xp.sin(theta)
    raise ValueError(f"unknown centrifugal reading {reading.centrifugal!r}")
