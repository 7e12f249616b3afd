"""Equilibrium of the turning vehicle, paper Eqs (11)-(13), SPEC §7.

The optional ``xp`` is the caller's :func:`turntrac.xp.namespace` of the values.
"""

from .xp import namespace


def pole_shift(F_cx, F_T_inner, F_T_outer, direction):
    r"""Forward shift s0 of the crawlers' poles from row 2 of Eq (11) [m].

    Ahead of its pole a crawler slides one way, behind it the other, against F_T per metre, so the net
    lateral resistance of both crawlers is 2 s0 (F_T,i + F_T,o) = F_cx. The pole moves towards the
    direction of travel: ``direction`` is +1 forward, -1 reversing.
    """
    return direction * F_cx / (2.0 * (F_T_inner + F_T_outer))


def resisting_moment(F_T_inner, F_T_outer, L, s0, turning, reading, xp=None):
    r"""Resisting moment I of the lateral (pushing) resistance [N·m].

    * consistent ("wong"): about the shape centre, I = (F_T,i + F_T,o)(L²/4 - s0²) (Wong's M_r).
    * as printed ("front_end"): lever arms from the front end, as the printed limits of Eq (11)
      imply, I = (F_T,i + F_T,o) L²/2.

    ``turning`` is False on a straight line, where nothing slides sideways and I = 0.
    """
    xp = namespace(F_T_inner, F_T_outer, L, s0, turning) if xp is None else xp
    total = F_T_inner + F_T_outer
    if reading.moment == "wong":
        I = total * (L * L / 4.0 - s0 * s0)
    elif reading.moment == "front_end":
        I = total * L * L / 2.0
    else:
        raise ValueError(f"unknown moment reading {reading.moment!r}")
    return xp.where(turning, I, 0.0)


def crawler_tractions(F_cy, R_inner, R_outer, I, F_cx, S0, B, direction, reading):
    r"""Traction forces (F_i, F_o) that the inner and outer crawlers must exert, Eqs (12)-(13) [N].

    From rows 1 and 3 of Eq (11):

    .. math:: F_o = F_{cy}/2 + R_o + (I - F_{cx} S_0)/B,\qquad F_i = F_{cy}/2 + R_i - (I - F_{cx} S_0)/B

    (``R_…`` signed: positive when the resistance points rearward). Eq (12) as printed has
    -(I + F_cx S0)/B for F_i, which violates row 1; only ``reading.eq12_misprint`` keeps it.
    Reversing (``direction`` = -1) mirrors the moment balance front to back: the pole moves
    rearward, and the outer crawler's extra traction points rearward.
    """
    k = direction
    outer = (I - k * F_cx * S0) / B
    inner = (I + k * F_cx * S0) / B if reading.eq12_misprint else outer
    return F_cy / 2.0 + R_inner - k * inner, F_cy / 2.0 + R_outer + k * outer
