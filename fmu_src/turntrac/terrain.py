"""What the TerrainTrack FMU computes, as a plain class: the steady formulas, or the soil-cell state
of SPEC §10 feeding the same equilibrium (:func:`turntrac.steady.turning_forces`).

The FMU class in ``fmu_src/terraintrack_slave.py`` only moves values between its variables and this
model.
"""

from functools import partial

from . import coupling
from .parameters import check_vehicle
from .resistance import shear_strength
from .sinkage import contact_time, ground_pressure
from .soil_cells import N_CELLS, SoilCells
from .classical import RHEOLOGICAL
from .steady import check_soil_model, printed_motion_resistance, steady_turn, turning_forces
from .xp import SCALAR


class TerrainModel:
    """Turning traction of both crawlers with (``soil_state=True``) or without the soil-cell state.

    Parameters
    ----------
    soil, reading : SoilParameters, Reading
    S0 : float
        Centroid behind the shape centre [m].
    mass : float or None
        Mass in the centrifugal terms [kg]; None means W/g.
    soil_state : bool
        True: outputs from the soil cells (history: creep, ruts, changing speeds). False: the
        algebraic steady formulas of the current inputs.
    n_cells : int
        Cells per crawler.
    start_undisturbed : bool
        Start from soil just loaded (age 0) instead of the steady state of the first inputs.
    thrust_law, k_ideal, K_shear, eps_slide, eps_speed
        The coupling's ground-force laws (:mod:`turntrac.coupling`).
    soil_model : int
        1 the paper's sediment (default), 2 Bekker-Janosi-Rankine, 3 firm ground; the classical models
        have no soil state (their sinkage does not depend on time).
    """

    def __init__(self, soil, reading, S0, mass=None, soil_state=True, n_cells=N_CELLS, start_undisturbed=False,
                 thrust_law=coupling.IDEAL, k_ideal=1e9, K_shear=0.02, eps_slide=1e-3, eps_speed=1e-2,
                 soil_model=RHEOLOGICAL):
        self.soil, self.reading, self.S0, self.mass = soil, reading, float(S0), mass
        self.soil_state, self.n_cells, self.start_undisturbed = bool(soil_state), int(n_cells), bool(start_undisturbed)
        self.thrust_law, self.k_ideal, self.K_shear = int(thrust_law), float(k_ideal), float(K_shear)
        self.eps_slide, self.eps_speed = float(eps_slide), float(eps_speed)
        check_soil_model(soil_model)
        self.soil_model = int(soil_model)
        # the classical baselines have no time in their sinkage: they are algebraic
        self.soil_state = self.soil_state and self.soil_model == RHEOLOGICAL
        self.cells = None
        self._laws_key = self._laws = None  # the thrust laws of the last ground_forces, and their arguments

    def check(self, v_left, v_right, W, B, L, b):
        check_vehicle(v_left, v_right, W, B, L, b, self.S0, 0.0 if self.mass is None else self.mass)

    def start(self, v_left, v_right, W, B, L, b):
        """Set the initial state for the first inputs and return the outputs at the start time."""
        self.check(v_left, v_right, W, B, L, b)
        self.soil.validate()
        if self.soil_state:
            if self.start_undisturbed:
                self.cells = SoilCells.undisturbed(self.n_cells, L)
            else:
                self.cells = SoilCells.steady(self.n_cells, L, (v_left, v_right), ground_pressure(W, b, L),
                                              self.soil, self.reading)
        return self.outputs(v_left, v_right, W, B, L, b)

    def step(self, dt, v_left, v_right, W, B, L, b, checked=False):
        """Advance by ``dt`` [s] with the inputs held constant; return the outputs at the end.

        ``checked``: the caller has checked the six inputs against their ranges (the FMU does, with its
        coupling inputs, in one pass); |S0| <= L/2 is checked here in any case. A caller that may refuse
        the step calls :meth:`checkpoint` before it and :meth:`rollback` to refuse it."""
        if not checked or not abs(self.S0) <= 0.5 * L:
            self.check(v_left, v_right, W, B, L, b)
        if self.soil_state:
            self.cells.remap(L)
            self.cells.advance(dt, (v_left, v_right), ground_pressure(W, b, L), self.soil, self.reading)
        return self.outputs(v_left, v_right, W, B, L, b)

    def checkpoint(self):
        """Save the soil state (if any) for :meth:`rollback`."""
        if self.soil_state:
            self.cells.checkpoint()

    def rollback(self):
        """Back to the soil state of the last :meth:`checkpoint` (a refused step)."""
        if self.soil_state:
            self.cells.rollback()

    def outputs(self, v_left, v_right, W, B, L, b):
        """Outputs for the current state and inputs (a SteadyTurn of floats)."""
        if not self.soil_state:
            res = steady_turn(v_left, v_right, W, B, L, b, S0=self.S0, soil=self.soil, reading=self.reading,
                              mass=self.mass, check=False, soil_model=self.soil_model)
            return res
        p = ground_pressure(W, b, L)
        Z, _, rut, R = self.cells.outputs((v_left, v_right), p, b, self.soil, self.reading)
        if R is None:
            R_left = R_right = printed_motion_resistance(0.5 * (v_left + v_right), b, L, p, self.soil, self.reading)
        else:
            R_left, R_right = R
        mc = self.reading.max_contact_time
        # (the cells' outputs are lists of floats, the inputs of one step numbers: the scalar path of turning_forces)
        return turning_forces(v_left, v_right, W, B, L, b, self.S0, self.soil, self.reading, self.mass,
                              Z[0], Z[1], R_left, R_right, rut[0], rut[1],
                              contact_time(L, v_left, mc), contact_time(L, v_right, mc), xp=SCALAR)

    def ground_forces(self, res, belt_left, belt_right, w, yaw_rate, W, B, L, b, jacobian=True):
        """Forces on the coupled vehicle (SPEC §11) at the current crawler speeds (from ``res``, the
        outputs of :meth:`outputs`), lateral velocity w [m/s] and yaw rate [rad/s], with the belt speeds
        commanded. Sinkage (through F_T) and the motion resistance come from the same model as the
        steady outputs. Returns (per_crawler, (Fx, Fy, Mz), jacobian); see :mod:`turntrac.coupling`
        (the Jacobian is None unless ``jacobian``)."""
        key = (belt_left, belt_right, W, L, b)
        if key != self._laws_key:  # (the laws of the last step kept: belts and geometry change seldom)
            self._laws_key, self._laws = key, self._thrust_laws(belt_left, belt_right, W, L, b)
        laws, slopes = self._laws
        return coupling.ground_forces(res.v, w, yaw_rate, *laws, B, L, res.F_T_left, res.F_T_right, res.R_left,
                                      res.R_right, self.eps_slide, self.eps_speed, slopes, jacobian)

    def _thrust_laws(self, belt_left, belt_right, W, L, b):
        """((left law, right law), their slopes dT/du or None): the thrust laws of the crawlers for the
        belt speeds, as functions of the crawler's ground speed."""
        if self.thrust_law == coupling.IDEAL:
            k = self.k_ideal
            laws = partial(coupling.thrust_ideal, belt_left, k_s=k), partial(coupling.thrust_ideal, belt_right, k_s=k)
            return laws, (-k, -k)  # dT/du of k (belt - u), exactly
        T_max = b * L * shear_strength(W / (2.0 * b * L), self.soil)
        return tuple(partial(coupling.thrust_janosi, belt, T_max=T_max, L=L, K=self.K_shear, v_eps=self.eps_speed)
                     for belt in (belt_left, belt_right)), None

    def get_state(self):
        return None if self.cells is None else self.cells.to_dict()

    def set_state(self, state):
        self.cells = None if state is None else SoilCells.from_dict(state)
