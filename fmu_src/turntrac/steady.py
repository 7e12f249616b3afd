"""The paper's steady turning-traction model, Eqs (1)-(13), assembled for whole arrays of operating points.

:func:`steady_turn` takes the crawler speeds, the load and the geometry (floats or arrays that
broadcast together), the soil parameters and a reading, and returns every intermediate and output
quantity as arrays, per side (left/right) and in the paper's notation (inner/outer).
"""

from dataclasses import dataclass, fields
from operator import attrgetter

import numpy as np

from . import classical, kinematics, sinkage
from .classical import BEKKER, RHEOLOGICAL, SOIL_MODELS
from .centrifugal import centrifugal_components
from .equilibrium import crawler_tractions, pole_shift, resisting_moment
from .parameters import BASE_CASE, SoilParameters, check_vehicle
from .readings import CONSISTENT
from .resistance import (motion_resistance_constant_sinkage, motion_resistance_local_sinkage,
                         pushing_resistance, shear_strength)
from .units import G
from .validation import InputRangeError
from .xp import namespace


@dataclass(slots=True)
class SteadyTurn:
    """Result of :func:`steady_turn`; every field an ndarray of the broadcast shape of the inputs (floats
    for one operating point). A plain record: the FMU makes one per step, and a frozen dataclass's
    constructor costs several times more."""

    v: np.ndarray            # [m/s] speed of the shape centre, (v_left + v_right)/2
    omega: np.ndarray        # [rad/s] yaw rate, positive counter-clockwise (left turn)
    r_turn: np.ndarray       # [m] signed r' (positive: centre on the left); +R_STRAIGHT when straight
    curvature: np.ndarray    # [1/m] signed 1/r'; 0 when straight
    left_inner: np.ndarray   # bool: the left crawler is the inner one
    p: np.ndarray            # [Pa] ground pressure W/(2bL)
    t_left: np.ndarray       # [s] contact time L/|v_left| (inf at rest; bounded as printed)
    t_right: np.ndarray      # [s]
    Z_left: np.ndarray       # [m] sinkage of the reading (mean sinkage; Eq 7 value as printed)
    Z_right: np.ndarray      # [m]
    rut_left: np.ndarray     # [m] rut depth p·J(t_c) left behind
    rut_right: np.ndarray    # [m]
    F_T_left: np.ndarray     # [N/m] pushing resistance per metre, Eq (6)
    F_T_right: np.ndarray    # [N/m]
    R_left: np.ndarray       # [N] magnitude of the motion resistance opposing the crawler's motion
    R_right: np.ndarray      # [N]
    F_cx: np.ndarray         # [N] centrifugal component away from the turn centre
    F_cy: np.ndarray         # [N] centrifugal component, rearward positive
    s0: np.ndarray           # [m] forward shift of the poles (clamped to ±L/2)
    M_r: np.ndarray          # [N.m] resisting moment I of the lateral resistance
    F_left: np.ndarray       # [N] traction force the left crawler must exert, forward positive
    F_right: np.ndarray      # [N]
    F_available: np.ndarray  # [N] largest traction the sediment carries per crawler, bL(c + p tanφ)
    lateral_feasible: np.ndarray   # bool: |s0| ≤ L/2 (m v²/r' ≤ (F_T,i + F_T,o) L)
    traction_feasible: np.ndarray  # bool: |F_left|, |F_right| ≤ F_available
    feasible: np.ndarray           # bool: both checks hold

    # paper notation, inner / outer by the turn direction: the properties F_i, F_o, Z_i, Z_o, R_i, R_o, F_T_i
    # and F_T_o, made by _paper_notation below

    def as_dict(self):
        """Every field and the paper-notation properties, as a dict of arrays."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        for name in ("F_i", "F_o", "Z_i", "Z_o", "R_i", "R_o", "F_T_i", "F_T_o"):
            out[name] = getattr(self, name)
        return out


def _paper_notation(left, right, inner):
    """A property of :class:`SteadyTurn`: the field ``left`` or ``right``, whichever crawler is the inner one
    (``inner`` True) or the outer one (False). One Python call per read: the FMU reads six every step."""
    get_left, get_right = attrgetter(left), attrgetter(right)

    def pick(self):
        li = self.left_inner
        if type(li) is bool:  # one operating point
            return get_left(self) if li is inner else get_right(self)
        return np.where(li == inner, get_left(self), get_right(self))
    return property(pick, doc=f"{left} or {right}: the {'inner' if inner else 'outer'} crawler's")


for _name, _left, _right in (("F", "F_left", "F_right"), ("Z", "Z_left", "Z_right"), ("R", "R_left", "R_right"),
                             ("F_T", "F_T_left", "F_T_right")):
    setattr(SteadyTurn, f"{_name}_i", _paper_notation(_left, _right, True))
    setattr(SteadyTurn, f"{_name}_o", _paper_notation(_left, _right, False))


def crawler_speeds(v, r_turn, B):
    """Crawler speeds (v_left, v_right) of a turn at speed v and signed radius r' (inverse of Eqs 3-5).

    v_left = v (1 - B/(2r')), v_right = v (1 + B/(2r')); r' = ±inf gives a straight line.
    """
    v = np.asarray(v, dtype=float)
    with np.errstate(divide="ignore"):
        k = np.asarray(B, dtype=float) / (2.0 * np.asarray(r_turn, dtype=float))
    return v * (1.0 - k), v * (1.0 + k)


def steady_turn(v_left, v_right, W=BASE_CASE["W"], B=BASE_CASE["B"], L=BASE_CASE["L"],
                b=BASE_CASE["b"], S0=BASE_CASE["S0"], soil=SoilParameters(), reading=CONSISTENT,
                mass=None, check=True, soil_model=RHEOLOGICAL):
    """Steady turning tractions, sinkages and resistances of both crawlers (paper Eqs 1-13, SPEC §2-§8).

    Parameters
    ----------
    v_left, v_right : float or ndarray
        Longitudinal ground speeds of the left and right crawler centre lines [m/s]; a left turn
        when ``v_right > v_left``.
    W : float or ndarray
        Vertical load carried by the sediment [N].
    B, L, b : float or ndarray
        Crawler spacing, contact length and width [m].
    S0 : float or ndarray
        Distance of the centroid behind the shape centre [m], |S0| ≤ L/2.
    soil : SoilParameters
        Sediment parameters (fields may be arrays broadcasting with the inputs).
    reading : Reading
        ``CONSISTENT`` (default) or ``AS_PRINTED``.
    mass : float or ndarray, optional
        Mass in the centrifugal terms [kg]; ``None`` (or 0) means W/g.
    check : bool
        Refuse out-of-range inputs with :class:`~turntrac.validation.InputRangeError`.
    soil_model : int
        1 the paper's rheological sediment (default), 2 Bekker-Janosi-Rankine, 3 firm ground (Wong);
        see :mod:`turntrac.classical`.

    Returns
    -------
    SteadyTurn
    """
    if check:
        check_vehicle(v_left, v_right, W, B, L, b, S0, 0.0 if mass is None else mass)
        soil.validate()
        check_soil_model(soil_model)
    inputs = [np.asarray(a, dtype=float) for a in (v_left, v_right, W, B, L, b, S0)]
    # soil parameters given as arrays take part in the broadcast shape
    shape = np.broadcast_shapes(*(a.shape for a in inputs), *(np.shape(x) for x in soil.__dict__.values()))
    v_left, v_right, W, B, L, b, S0 = (np.broadcast_to(a, shape) for a in inputs)

    p = sinkage.ground_pressure(W, b, L)
    t_left = sinkage.contact_time(L, v_left, reading.max_contact_time)
    t_right = sinkage.contact_time(L, v_right, reading.max_contact_time)
    if soil_model != RHEOLOGICAL:  # classical baselines: sinkage and resistance without time
        Z, R = classical_soil(W, L, b, p, soil, soil_model)
        return turning_forces(v_left, v_right, W, B, L, b, S0, soil, reading, mass, Z, Z, R, R, Z, Z,
                              t_left, t_right, soil_model)

    # sinkage, Eqs (1) and (7), from the contact time of each crawler
    Z_left = sinkage.crawler_sinkage(p, t_left, soil, reading)
    Z_right = sinkage.crawler_sinkage(p, t_right, soil, reading)

    # motion resistance magnitudes, Eqs (2) and (8)
    if reading.resistance_speed == "crawler":
        R_left = motion_resistance_local_sinkage(b, L, v_left, p, soil)
        R_right = motion_resistance_local_sinkage(b, L, v_right, p, soil)
    else:
        R_left = R_right = printed_motion_resistance(kinematics.vehicle_speed(v_left, v_right), b, L, p, soil,
                                                     reading)
    return turning_forces(v_left, v_right, W, B, L, b, S0, soil, reading, mass, Z_left, Z_right, R_left, R_right,
                          sinkage.rut_depth(p, t_left, soil, reading), sinkage.rut_depth(p, t_right, soil, reading),
                          t_left, t_right)


def check_soil_model(soil_model):
    if soil_model not in SOIL_MODELS:
        raise InputRangeError(f"soil_model = {soil_model!r} is outside its valid range {sorted(SOIL_MODELS)} "
                              f"({'; '.join(f'{k} {v}' for k, v in SOIL_MODELS.items())})")


def classical_soil(W, L, b, p, soil, soil_model):
    """(sinkage Z [m], motion resistance R [N]) of a crawler on a classical soil model (SPEC §12)."""
    if soil_model == BEKKER:
        Z = classical.bekker_sinkage(p, b, soil)
        return Z, classical.compaction_resistance(Z, b, soil)
    _, R = classical.firm_ground(W, L, soil)
    return 0.0 * p, R


def lateral_resistance(Z, W, L, b, soil, soil_model):
    """Lateral resistance per metre of crawler [N/m] of the soil model: Eq (6) for the paper's sediment."""
    if soil_model == RHEOLOGICAL:
        return pushing_resistance(Z, soil)
    if soil_model == BEKKER:
        return classical.bekker_lateral_resistance(Z, sinkage.ground_pressure(W, b, L), b, soil)
    return classical.firm_ground(W, L, soil)[0] + 0.0 * Z


def printed_motion_resistance(v, b, L, p, soil, reading):
    """Motion resistance of Eq (8) as printed, the same for both crawlers [N].

    u = |v| (vehicle speed, at least L/max_contact_time), Z_x = Eq (7) as printed at t = L/u.
    """
    xp = namespace(v, L)
    u = xp.maximum(xp.abs(v), L / reading.max_contact_time)
    Z_x = sinkage.crawler_sinkage(p, L / u, soil, reading)
    return motion_resistance_constant_sinkage(b, L, u, Z_x, soil)


def turning_forces(v_left, v_right, W, B, L, b, S0, soil, reading, mass, Z_left, Z_right, R_left, R_right,
                   rut_left, rut_right, t_left, t_right, soil_model=RHEOLOGICAL, xp=None):
    """Kinematics, pushing resistance, centrifugal force and equilibrium (Eqs 3-6, 9-13, SPEC §8 checks)
    for given sinkages and motion resistances of the crawlers.

    The steady model (:func:`steady_turn`) and the soil-state model feed this with their own Z_c
    (sinkage, m) and R_c (magnitude of the motion resistance, N). Plain floats give floats (fast, one
    operating point); arrays give arrays. ``xp``: the caller's :func:`turntrac.xp.namespace` of the values,
    if it knows it (saves finding it again).
    """
    if xp is None:
        xp = namespace(v_left, v_right, W, B, L, S0, Z_left, Z_right, R_left, R_right, 0.0 if mass is None else mass)
    m = W / G if mass is None else xp.where(mass > 0.0, mass, W / G)

    # kinematics, Eqs (3)-(5)
    v = kinematics.vehicle_speed(v_left, v_right)
    omega = kinematics.yaw_rate(v_left, v_right, B)
    r_turn = kinematics.turn_radius(v, omega, xp)
    left_inner = kinematics.left_is_inner(r_turn, omega, xp)
    turning = omega != 0.0
    direction = xp.where(v < 0.0, -1.0, 1.0)

    # lateral (pushing) resistance per metre, Eq (6) for the paper's sediment
    F_T_left = lateral_resistance(Z_left, W, L, b, soil, soil_model)
    F_T_right = lateral_resistance(Z_right, W, L, b, soil, soil_model)

    # motion resistance, signed: positive = rearward on the vehicle
    if reading.resistance_direction == "motion":  # opposes each crawler's motion, none at rest
        R_left_s, R_right_s = xp.sign(v_left) * R_left, xp.sign(v_right) * R_right
    else:  # always rearward; nothing resists a vehicle at rest
        moving = xp.logical_or(v_left != 0.0, v_right != 0.0)
        R_left_s, R_right_s = xp.where(moving, R_left, 0.0), xp.where(moving, R_right, 0.0)
    R_left, R_right = xp.abs(R_left_s), xp.abs(R_right_s)

    # paper notation
    F_T_i, F_T_o = xp.swap(left_inner, F_T_left, F_T_right)
    R_i_s, R_o_s = xp.swap(left_inner, R_left_s, R_right_s)

    # centrifugal components and pole shift, Eqs (9)-(10) and row 2 of Eq (11)
    F_cx, _ = centrifugal_components(m, v, omega, r_turn, S0, 0.0, reading, xp)
    s0_free = pole_shift(F_cx, F_T_i, F_T_o, direction)
    lateral_feasible = xp.abs(s0_free) <= L / 2.0
    s0 = xp.clip(s0_free, -L / 2.0, L / 2.0) + 0.0  # + 0.0: no negative zero when straight
    _, F_cy = centrifugal_components(m, v, omega, r_turn, S0, s0, reading, xp)

    # moment and tractions, rows 1 and 3 of Eq (11), Eqs (12)-(13)
    M_r = resisting_moment(F_T_i, F_T_o, L, s0, turning, reading, xp)
    F_i, F_o = crawler_tractions(F_cy, R_i_s, R_o_s, M_r, F_cx, S0, B, direction, reading)
    F_left, F_right = xp.swap(left_inner, F_i, F_o)

    # checks of SPEC §8
    p = sinkage.ground_pressure(W, b, L)
    F_available = b * L * shear_strength(p, soil)
    traction_feasible = xp.logical_and(xp.abs(F_left) <= F_available, xp.abs(F_right) <= F_available)

    # (positional: a third of the cost of 26 keywords, which the FMU pays every step; the order of the fields)
    return SteadyTurn(v, omega, r_turn, kinematics.curvature(v, omega, xp), left_inner, p, t_left, t_right, Z_left,
                      Z_right, rut_left, rut_right, F_T_left, F_T_right, R_left, R_right, F_cx, F_cy, s0, M_r, F_left,
                      F_right, F_available, lateral_feasible, traction_feasible,
                      xp.logical_and(lateral_feasible, traction_feasible))


#: Points per block in :func:`steady_turn_table`: blocks of this size stay in the processor's cache,
#: which makes the vectorised model about 2-3x faster than one call on 10^6 points.
CHUNK = 16384


def steady_turn_table(v_left, v_right, chunk=CHUNK, **kwargs):
    """:func:`steady_turn` over many points in blocks of ``chunk``, as a dict of flat arrays.

    Every array argument (``v_left``, ``v_right`` and any of ``W, B, L, b, S0, mass``) is broadcast
    to a common shape and flattened; soil parameters are scalars here. The keys are the fields and
    paper-notation properties of :class:`SteadyTurn`.
    """
    names = [k for k in ("W", "B", "L", "b", "S0", "mass") if k in kwargs and kwargs[k] is not None]
    arrays = np.broadcast_arrays(np.asarray(v_left, dtype=float), np.asarray(v_right, dtype=float),
                                 *(np.asarray(kwargs[k], dtype=float) for k in names))
    flat = [a.ravel() for a in arrays]
    n = flat[0].size
    out = {}
    for start in range(0, n, chunk):
        sl = slice(start, start + chunk)
        args = dict(kwargs, **{k: a[sl] for k, a in zip(names, flat[2:])})
        part = steady_turn(flat[0][sl], flat[1][sl], **args).as_dict()
        if not out:  # each block goes straight into the table while it is still in the cache
            out = {k: np.empty(n, dtype=np.asarray(v).dtype) for k, v in part.items()}
        for k, v in part.items():
            out[k][sl] = v
    return out
