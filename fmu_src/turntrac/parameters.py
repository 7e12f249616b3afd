"""Parameters of the paper (Tables 3-5, Eq 6) and its base case, in SI, each with its source.

The paper's value and unit stand beside each SI value. Unit readings follow ``SPEC.md`` §1:

* Table 4 gives Ẽ1, Ẽ2 "in MPa" and η̃ "in GPa·s". They are stress *per unit displacement*
  (Eq 1 maps a stress to a displacement), read as MPa/m and GPa·s/m: the plate test then settles
  8.8 mm instantly at 30 kPa, a plausible figure (other readings give 0.009 mm or 8.8 m).
* Table 5 (Eq 2) gives τ in kPa for s and z in m and t in s. The time enters as t/(1 s), so E1 is in
  Pa/m and E2, E3, E4 in Pa/m² after multiplying by 1000.
* Eq (6) F_T = 8.817 z + 12.82 is read as kN/m with z in m: F_T [N/m] = 8817·z + 12 820.
"""

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from .validation import InputRangeError, check_range, check_ranges, range_table


@dataclass(frozen=True)
class SoilParameters:
    """Sediment-simulant parameters, SI. Fields may be numpy arrays (they broadcast with the inputs)."""

    E1_tilde: float = 3.398e6      # [Pa/m]  Table 4: Ẽ1 = 3.398 "MPa", read as MPa/m
    E2_tilde: float = 5.588e6      # [Pa/m]  Table 4: Ẽ2 = 5.588 "MPa", read as MPa/m
    eta_tilde: float = 1.28242e11  # [Pa.s/m] Table 4: η̃ = 128.242 "GPa·s", read as GPa·s/m
    E1: float = 0.69e3             # [Pa/m]  Table 5: E1 = 0.69 (τ in kPa, s in m)
    E2: float = 0.02e3             # [Pa/m2] Table 5: E2 = 0.02 (τ in kPa, s in m, t/(1 s))
    E3: float = 0.9e3              # [Pa/m2] Table 5: E3 = 0.9  (τ in kPa, s and z in m, t/(1 s))
    E4: float = 0.58e3             # [Pa/m2] Table 5: E4 = 0.58 (τ in kPa, s and z in m, t/(1 s))
    M1: float = -0.46              # [1]     Table 5: M1 = -0.46 (also stands for the undefined M3)
    M2: float = -3.59              # [1]     Table 5: M2 = -3.59
    a_T: float = 8.817e3           # [N/m2]  Eq (6): 8.817 kN/m per m of sinkage
    c_T: float = 12.82e3           # [N/m]   Eq (6): 12.82 kN/m
    c: float = 6.2e3               # [Pa]    Table 3: simulant cohesion 6.2 kPa
    phi: float = math.radians(1.72)  # [rad] Table 3: simulant friction angle 1.72°
    # classical baselines (SPEC §12; soil_model 2 and 3)
    bekker_n: float = 1.0          # [1]     Bekker sinkage exponent: 1, the linear law of Eq (1)'s spring
    bekker_kc: float = 0.0         # [N/m]   Bekker cohesive modulus (z read as z/(1 m)): 0, no width effect
    bekker_kphi: float = 3.398e6   # [Pa]    Bekker frictional modulus: Ẽ1·(1 m) (Table 4), so that n = 1
                                   #         reproduces Eq (1)'s instantaneous sinkage
    gamma_sub: float = (1315.0 - 1025.0) * 9.81  # [N/m3] submerged unit weight: Table 3 wet density
                                   #         1.315 t/m3 less sea water 1.025 t/m3, times g
    mu_t: float = 0.5              # [1]     Wong's lateral resistance coefficient (SPEC §12 check value)
    f_r: float = 0.06              # [1]     Wong's motion resistance coefficient (SPEC §12 check value)

    def replace(self, **changes):
        """A copy with some fields changed (``dataclasses.replace``)."""
        return replace(self, **changes)

    def validate(self):
        """Raise :class:`~turntrac.validation.InputRangeError` for any field outside its range."""
        for f in fields(self):
            lo, hi, lo_open, hi_open, unit, _ = SOIL_RANGES[f.name]
            check_range(f.name, getattr(self, f.name), lo, hi, lo_open, hi_open, unit)
        return self


#: name -> (lower, upper, lower open, upper open, unit, description). Shared by the package's checks
#: and the FMU's min/max attributes. The bounds are those under which the equations are defined:
#: positive stiffnesses and viscosity (Eq 1), exponents that keep t^(-M) finite at t = 0 (Eq 2),
#: a pushing resistance that stays positive (Eq 6), a friction angle below 90°.
SOIL_RANGES = {
    "E1_tilde": (0.0, math.inf, True, True, "Pa/m", "Compressive elastic parameter of the Hooke spring, Eq (1), Table 4"),
    "E2_tilde": (0.0, math.inf, True, True, "Pa/m", "Compressive elastic parameter of the Kelvin unit, Eq (1), Table 4"),
    "eta_tilde": (0.0, math.inf, True, True, "Pa.s/m", "Compressive viscous parameter of the Kelvin unit, Eq (1), Table 4"),
    "E1": (0.0, math.inf, False, True, "Pa/m", "Shear coefficient of s, Eq (2), Table 5 (x1000: kPa to Pa)"),
    "E2": (0.0, math.inf, False, True, "Pa/m2", "Shear coefficient of t^-M1 s^2, Eq (2), Table 5 (t read as t/(1 s))"),
    "E3": (0.0, math.inf, False, True, "Pa/m2", "Shear coefficient of t^-M2 s z, Eq (2), Table 5 (t read as t/(1 s))"),
    "E4": (0.0, math.inf, False, True, "Pa/m2", "Shear coefficient of t^-M1 s z, Eq (2), Table 5 (t read as t/(1 s))"),
    "M1": (-6.0, 0.0, False, False, "1", "Time exponent M1 of Eq (2), Table 5; also read for the undefined M3"),
    "M2": (-6.0, 0.0, False, False, "1", "Time exponent M2 of Eq (2), Table 5"),
    "a_T": (0.0, math.inf, False, True, "N/m2", "Pushing resistance per metre of crawler per metre of sinkage, Eq (6)"),
    "c_T": (0.0, math.inf, True, True, "N/m", "Pushing resistance per metre of crawler at zero sinkage, Eq (6)"),
    "c": (0.0, math.inf, False, True, "Pa", "Cohesion of the simulant, Table 3 (Mohr-Coulomb cap, traction available)"),
    "phi": (0.0, math.pi / 2, False, True, "rad", "Internal friction angle of the simulant, Table 3"),
    "bekker_n": (0.1, 5.0, False, False, "1", "Bekker sinkage exponent n (soil_model 2)"),
    "bekker_kc": (0.0, math.inf, False, True, "N/m", "Bekker cohesive modulus k_c, z read as z/(1 m) (soil_model 2)"),
    "bekker_kphi": (0.0, math.inf, True, True, "Pa", "Bekker frictional modulus k_phi, z read as z/(1 m); "
                    "default Etilde1 x 1 m (soil_model 2)"),
    "gamma_sub": (0.0, math.inf, False, True, "N/m3", "Submerged unit weight of the sediment, for Rankine side "
                  "bulldozing (soil_model 2)"),
    "mu_t": (0.0, 10.0, False, False, "1", "Lateral resistance coefficient of firm ground, Wong (soil_model 3)"),
    "f_r": (0.0, 10.0, False, False, "1", "Motion resistance coefficient of firm ground, Wong (soil_model 3)"),
}

#: The paper's base case (Section 4.2, Figs 13-15), SI.
BASE_CASE = {
    "W": 225e3,   # [N] "W = 225 kN"
    "B": 2.4,     # [m] crawler spacing, Figs 13, 15
    "L": 3.3,     # [m] contact length, Figs 13, 14
    "b": 1.0,     # [m] crawler width, Figs 13-15
    "v": 1.0,     # [m/s] turning velocity, Figs 14, 15
    "S0": 0.2,    # [m] centroid behind shape centre: not given by the paper; SPEC §0 assumption
}

#: Turn of the FMU's start values: the base case at r' = 3 m to the left (SPEC §8's example).
BASE_RADIUS = 3.0  # [m]

#: name -> (lower, upper, lower open, upper open, unit, description) for the vehicle inputs.
VEHICLE_RANGES = {
    "v_left": (-100.0, 100.0, False, False, "m/s", "Longitudinal ground speed of the left crawler's centre line"),
    "v_right": (-100.0, 100.0, False, False, "m/s", "Longitudinal ground speed of the right crawler's centre line"),
    "W": (0.0, 1e8, True, False, "N", "Vertical load carried by the sediment (submerged weight)"),
    "B": (0.0, 50.0, True, False, "m", "Crawler spacing (centre line to centre line)"),
    "L": (0.0, 50.0, True, False, "m", "Contact length of each crawler"),
    "b": (0.0, 10.0, True, False, "m", "Width of each crawler"),
    "mass": (0.0, 1e7, False, False, "kg", "Mass in the centrifugal terms; 0 means W/g"),
    "belt_left": (-100.0, 100.0, False, False, "m/s", "Belt speed commanded to the left crawler (coupling, SPEC 11)"),
    "belt_right": (-100.0, 100.0, False, False, "m/s", "Belt speed commanded to the right crawler (coupling, SPEC 11)"),
    "w": (-100.0, 100.0, False, False, "m/s", "Lateral velocity of the shape centre, to the right (coupling)"),
    "yaw_rate": (-100.0, 100.0, False, False, "rad/s", "Yaw rate of the body, counter-clockwise (coupling)"),
}

#: name -> (lower, upper, lower open, upper open, unit, description) of the coupling parameters.
COUPLING_RANGES = {
    "k_ideal": (0.0, 1e15, True, False, "N.s/m", "Stiffness of the ideal thrust law T = k_ideal (belt - u)"),
    "K_shear": (0.0, 10.0, True, False, "m", "Shear deformation modulus K of the Janosi-Hanamoto law "
                "(assumed 0.02 m: the paper gives none)"),
    "eps_slide": (0.0, 10.0, True, False, "m/s", "Sliding speed over which the lateral Coulomb law is "
                  "regularised: f = -F_T sat(slide/eps_slide)"),
    "eps_speed": (0.0, 10.0, True, False, "m/s", "Crawler speed over which the motion resistance changes "
                  "sign (-R sat(u/eps_speed)); also the slip floor of the Janosi law"),
}


def check_vehicle(v_left, v_right, W, B, L, b, S0, mass=0.0):
    """Refuse vehicle inputs outside their ranges (S0 must lie within the footprint, |S0| <= L/2)."""
    values = (v_left, v_right, W, B, L, b, mass)
    if all(type(x) is float for x in values) and type(S0) is float:  # one operating point (an FMU step)
        check_ranges(_VEHICLE_TABLE, values)
        if abs(S0) <= L / 2.0:
            return
    for (name, lo, hi, lo_open, hi_open, unit), value in zip(_VEHICLE_TABLE, values):
        check_range(name, value, lo, hi, lo_open, hi_open, unit)
    check_range("S0", S0, unit="m")
    s, half = np.broadcast_arrays(np.asarray(S0, dtype=float), np.asarray(L, dtype=float) / 2.0)
    bad = np.abs(s) > half
    if np.any(bad):
        h = float(half[bad].flat[0])
        raise InputRangeError(
            f"S0 = {float(s[bad].flat[0])!r} m is outside its valid range [-L/2, L/2] = [{-h:g}, {h:g}] m")


#: check_ranges rows of the vehicle inputs of check_vehicle, in its argument order
_VEHICLE_TABLE = range_table(VEHICLE_RANGES, ("v_left", "v_right", "W", "B", "L", "b", "mass"))
