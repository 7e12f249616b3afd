"""VehicleDynamics: FMI 2.0 co-simulation FMU of the crawler vehicle's planar rigid-body motion (SPEC §11).

A thin wrapper around :mod:`turntrac.vehicle`: its inputs are what TerrainTrack knows of the ground — the
crawlers' thrusts with their slopes, their motion resistances and their lateral (pushing) resistances
per metre; the stiff, non-smooth ground laws themselves (regularised Coulomb, the sign of the motion
resistance; :mod:`turntrac.coupling`) are evaluated here, inside the backward Euler step of the body,
so that they are integrated implicitly (SPEC §11: keep the stiff loop inside one FMU). Outputs are the
velocities TerrainTrack needs and the pose.

Bad values never reach the host as an exception (pythonfmu 0.7.0 turns one into fmi2Fatal): doStep
returns fmi2Discard and logs, with status fmi2Error, a message naming the variable, its value and its
valid range; the state and the outputs stay as they were. See docs/robustness.md.
"""

import math
import operator

import pythonfmu
from pythonfmu import Fmi2Slave
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

try:  # the FMU's own copy of turntrac (fmu_loader.py, copied beside this file by build_fmu.py)
    from vehicledynamics_slave_loader import private_package
except ImportError:  # run from the source tree: the package as installed
    from contextlib import nullcontext as private_package

with private_package("turntrac"):
    from turntrac import BASE_CASE, InputRangeError
    from turntrac.fmi_description import (FastRealAccess, VariableSpec, complete_model_description,
                                          register_variables)
    from turntrac.units import G
    from turntrac.validation import RangeTable, check_range, check_ranges
    from turntrac import coupling, vehicle

_BIG = 1e12  # bound of the force inputs [N, N.m] and of their derivatives
#: Default of the parameter max_step [s]: the longest communication step accepted (the implicit Euler
#: step is stable for any step, but a step of seconds no longer follows the ground forces).
MAX_STEP = 1.0
_MAX_STEP_LIMIT = 1e6  # [s] largest value of max_step itself

#: Every variable of VehicleDynamics, in value-reference order.
VARIABLES = (
    VariableSpec("thrust_left", "input", "Real", 0.0, "N", "Thrust of the left crawler at the ground speed "
                 "u_lin - omega_lin B/2, as evaluated by TerrainTrack (forward positive)", -_BIG, _BIG),
    VariableSpec("thrust_right", "input", "Real", 0.0, "N", "Thrust of the right crawler as evaluated by "
                 "TerrainTrack (forward positive)", -_BIG, _BIG),
    VariableSpec("dthrust_left", "input", "Real", 0.0, "N.s/m", "Slope dT/du of the left thrust in the left "
                 "crawler's ground speed (the thrust is linearised across the step)", -_BIG, _BIG),
    VariableSpec("dthrust_right", "input", "Real", 0.0, "N.s/m", "Slope dT/du of the right thrust in the right "
                 "crawler's ground speed", -_BIG, _BIG),
    VariableSpec("R_left", "input", "Real", 0.0, "N", "Magnitude of the left crawler's motion resistance "
                 "(applied as -R sat(u_k/eps_speed))", 0.0, _BIG),
    VariableSpec("R_right", "input", "Real", 0.0, "N", "Magnitude of the right crawler's motion resistance",
                 0.0, _BIG),
    VariableSpec("F_T_left", "input", "Real", 0.0, "N/m", "Lateral (pushing) resistance per metre of the left "
                 "crawler (applied as -F_T sat(slide/eps_slide) along its length)", 0.0, _BIG),
    VariableSpec("F_T_right", "input", "Real", 0.0, "N/m", "Lateral (pushing) resistance per metre of the "
                 "right crawler", 0.0, _BIG),
    VariableSpec("u_lin", "input", "Real", 0.0, "m/s", "Forward velocity at which TerrainTrack evaluated the "
                 "thrusts (its u_lin)", -100.0, 100.0),
    VariableSpec("omega_lin", "input", "Real", 0.0, "rad/s", "Yaw rate at which TerrainTrack evaluated the "
                 "thrusts (its omega_lin)", -100.0, 100.0),
    VariableSpec("W", "parameter", "Real", BASE_CASE["W"], "N", "Weight carried by the sediment; the mass is "
                 "W/g unless mass > 0", 0.0, 1e8),
    VariableSpec("mass", "parameter", "Real", 0.0, "kg", "Vehicle mass; 0 means W/g with g = 9.81 m/s2",
                 0.0, 1e7),
    VariableSpec("I_G", "parameter", "Real", 0.0, "kg.m2", "Yaw inertia about the centroid; 0 means "
                 "m (B^2 + L^2)/12, a uniform B x L rectangle (assumed: the paper gives none)", 0.0, 1e10),
    VariableSpec("B", "parameter", "Real", BASE_CASE["B"], "m", "Crawler spacing (for the crawler ground "
                 "speeds and the default inertia)", 0.0, 50.0),
    VariableSpec("L", "parameter", "Real", BASE_CASE["L"], "m", "Contact length (for the default inertia and "
                 "the range of S0)", 0.0, 50.0),
    VariableSpec("S0", "parameter", "Real", BASE_CASE["S0"], "m", "Distance of the centroid behind the shape "
                 "centre, |S0| <= L/2", -25.0, 25.0),
    VariableSpec("u0", "parameter", "Real", 0.0, "m/s", "Initial forward velocity of the shape centre",
                 -100.0, 100.0),
    VariableSpec("w0", "parameter", "Real", 0.0, "m/s", "Initial lateral velocity of the shape centre",
                 -100.0, 100.0),
    VariableSpec("omega0", "parameter", "Real", 0.0, "rad/s", "Initial yaw rate", -100.0, 100.0),
    VariableSpec("X0", "parameter", "Real", 0.0, "m", "Initial world X of the shape centre"),
    VariableSpec("Y0", "parameter", "Real", 0.0, "m", "Initial world Y of the shape centre"),
    VariableSpec("psi0", "parameter", "Real", 0.0, "rad", "Initial heading of the body's forward axis from "
                 "world X, counter-clockwise"),
    VariableSpec("n_sub", "parameter", "Integer", 1, "", "Sub-steps per communication step (backward Euler "
                 "on the ground forces, solved by Newton's method)", 1, 100000),
    VariableSpec("eps_slide", "parameter", "Real", 1e-3, "m/s", "Sliding speed over which the lateral Coulomb "
                 "law is regularised (the same as TerrainTrack's eps_slide)", 0.0, 10.0),
    VariableSpec("eps_speed", "parameter", "Real", 1e-2, "m/s", "Crawler speed over which the motion "
                 "resistance changes sign (the same as TerrainTrack's eps_speed)", 0.0, 10.0),
    VariableSpec("u", "output", "Real", None, "m/s", "Forward velocity of the shape centre (body frame)"),
    VariableSpec("w", "output", "Real", None, "m/s", "Lateral velocity of the shape centre, to the right"),
    VariableSpec("omega", "output", "Real", None, "rad/s", "Yaw rate, counter-clockwise"),
    VariableSpec("v_left", "output", "Real", None, "m/s", "Ground speed of the left crawler centre line, "
                 "u - omega B/2"),
    VariableSpec("v_right", "output", "Real", None, "m/s", "Ground speed of the right crawler centre line, "
                 "u + omega B/2"),
    VariableSpec("X", "output", "Real", None, "m", "World X of the shape centre"),
    VariableSpec("Y", "output", "Real", None, "m", "World Y of the shape centre"),
    VariableSpec("psi", "output", "Real", None, "rad", "Heading of the body's forward axis from world X, "
                 "counter-clockwise"),
    # last, so that the value references of the variables above stay as they were
    VariableSpec("max_step", "parameter", "Real", MAX_STEP, "s",
                 "Longest communication step size accepted; a doStep with a step size outside (0, max_step] "
                 "is refused with fmi2Discard", 0.0, _MAX_STEP_LIMIT),
)

_GROUND = ("thrust_left", "thrust_right", "dthrust_left", "dthrust_right", "R_left", "R_right", "F_T_left",
           "F_T_right", "u_lin", "omega_lin")
_STATE = ("u", "w", "omega", "X", "Y", "psi")
_POSITIVE = ("W", "B", "L", "max_step", "eps_slide", "eps_speed")  # parameters whose lower bound 0 is excluded
_UNIT = {s.name: s.unit for s in VARIABLES}
#: Range-check rows (validation.RangeTable) of every parameter and of every ground input. (Plain loops: a
#: comprehension here would look its names up in the module's globals, which in pythonfmu's second run of
#: this file may be another build's; see the end of the file.)
_PARAMETER_CHECKS, _GROUND_CHECKS = [], []
for _s in VARIABLES:
    if _s.causality == "parameter":
        _PARAMETER_CHECKS.append((_s.name, _s.min, _s.max, _s.name in _POSITIVE, False, _s.unit))
    elif _s.causality == "input":
        _GROUND_CHECKS.append((_s.name, _s.min, _s.max, False, False, _s.unit))
_PARAMETER_CHECKS, _GROUND_CHECKS = RangeTable(_PARAMETER_CHECKS), RangeTable(_GROUND_CHECKS)
assert tuple(c[0] for c in _GROUND_CHECKS) == _GROUND
_PARAMETER_NAMES = tuple(c[0] for c in _PARAMETER_CHECKS)
_ground_inputs = operator.attrgetter(*_GROUND)  # slave -> the tuple of its ground inputs
_state = operator.attrgetter(*_STATE)
_INF = math.inf
_isfinite = math.isfinite


def _parameter_property(name):
    """A parameter as a property: writing it (fmi2SetReal/Integer, fmi2SetFMUstate, Python code) marks
    the checked parameters as stale, so that the next doStep checks them again."""
    key = "_parameter_" + name

    def get(self):
        return self.__dict__[key]

    def set(self, value):
        self.__dict__[key] = value
        self.__dict__["_checked"] = None

    return property(get, set, doc=f"parameter {name} (writing it makes doStep check the parameters again)")


class VehicleDynamics(FastRealAccess, Fmi2Slave):
    """Planar rigid body of a twin-crawler vehicle driven by the ground forces of TerrainTrack."""

    author = "Deep-sea crawler co-simulation team"
    description = ("Planar rigid-body dynamics (u, w, omega, X, Y, psi) of a twin-crawler mining vehicle "
                   "on the ground forces of TerrainTrack, FMI 2.0 co-simulation (SPEC 11)")
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_variables(self, VARIABLES, pythonfmu)
        self._ok = False
        self._checked = None  # the checked parameters (see _parameters); None: to be checked

    def to_xml(self, model_options=dict()):
        # the velocities and the pose are states: outputs depend on no input directly
        root = complete_model_description(super().to_xml(model_options), VARIABLES,
                                          initial_dependencies=("parameter",))
        for unknown in root.find("ModelStructure/Outputs"):
            unknown.set("dependencies", "")
            unknown.attrib.pop("dependenciesKind", None)
        return root

    def _parameters(self):
        """(m, I_G, B, S0, L, eps_slide, eps_speed, n_sub, max_step) after checking every parameter's
        range; kept until a parameter is written again (then checked again at the next doStep)."""
        check_ranges(_PARAMETER_CHECKS, tuple(float(getattr(self, name)) for name in _PARAMETER_NAMES))
        W, B, L, S0 = float(self.W), float(self.B), float(self.L), float(self.S0)
        if abs(S0) > L / 2:
            raise InputRangeError(f"S0 = {S0!r} m is outside its valid range [-L/2, L/2] = [{-L / 2:g}, {L / 2:g}] m")
        m = float(self.mass) if float(self.mass) > 0 else W / G
        I_G = float(self.I_G) if float(self.I_G) > 0 else vehicle.yaw_inertia_default(m, B, L)
        checked = (m, I_G, B, S0, L, float(self.eps_slide), float(self.eps_speed), int(self.n_sub),
                   float(self.max_step))
        self._checked = checked
        return checked

    def _publish_speeds(self, B):
        self.v_left, self.v_right = vehicle.crawler_ground_speeds(self.u, self.omega, B)

    def enter_initialization_mode(self):
        """The initial state as outputs already in initialisation mode (some masters, OSP's libcosim,
        copy connected outputs to inputs before initialisation ends); checked again when it ends."""
        try:
            B = float(self.B)
            self.u, self.w, self.omega = float(self.u0), float(self.w0), float(self.omega0)
            self.X, self.Y, self.psi = float(self.X0), float(self.Y0), float(self.psi0)
            self._publish_speeds(B)
        except Exception:  # refused values are reported when initialisation ends
            pass

    def exit_initialization_mode(self):
        """Check the parameters and set the initial state (outputs at t = 0).

        pythonfmu 0.7.0 ignores the return value and turns an exception into fmi2Fatal, so a refused
        parameter cannot make exitInitializationMode return fmi2Error: it returns fmi2OK, the message is
        logged with status fmi2Error, and every doStep returns fmi2Discard with the message."""
        self._ok = False
        try:
            B = self._parameters()[2]
            self.u, self.w, self.omega = float(self.u0), float(self.w0), float(self.omega0)
            self.X, self.Y, self.psi = float(self.X0), float(self.Y0), float(self.psi0)
            self._publish_speeds(B)
            self._ok = True
        except InputRangeError as err:
            self.log(f"{err}; refused at initialisation: doStep returns fmi2Discard until it is valid",
                     Fmi2Status.error)
        except Exception as err:
            self.log(f"exitInitializationMode: unexpected {type(err).__name__}: {err}", Fmi2Status.error)

    def do_step(self, current_time, step_size):
        """One step; fmi2Discard (False) with a logged message for anything refused or unexpected.

        The parameters are checked when initialisation ends and again only after one has been written;
        the communication point, the step size and the ground inputs at every step. A refused step
        changes neither the state nor any output."""
        try:
            p = self._checked
            if p is None:  # not checked since a parameter was written (or refused): check them now
                p = self._parameters()
            m, I_G, B, S0, L, eps_slide, eps_speed, n_sub, max_step = p
            if not -_INF < current_time < _INF:
                check_range("current communication point", float(current_time), unit="s")
            if not 0.0 < step_size <= max_step:
                check_range("step size", float(step_size), 0.0, max_step, lo_open=True, unit="s")
            g = check_ranges(_GROUND_CHECKS, _ground_inputs(self))
            if not self._ok:
                self.exit_initialization_mode()
                if not self._ok:
                    return False
            new = vehicle.step_nonlinear(_state(self), step_size,
                                         self._ground(g, B, L, eps_slide, eps_speed), m, I_G, S0, n_sub)
            u, w, omega, X, Y, psi = new
            if not (_isfinite(u) and _isfinite(w) and _isfinite(omega) and _isfinite(X) and _isfinite(Y)
                    and _isfinite(psi)):
                raise InputRangeError(f"the step of {step_size!r} s gave a non-finite state "
                                      f"{dict(zip(_STATE, new))!r}; the step is refused and the state kept")
            v_left, v_right = vehicle.crawler_ground_speeds(u, omega, B)
        except (InputRangeError, ZeroDivisionError) as err:
            self.log(str(err), Fmi2Status.error)
            return False
        except Exception as err:  # never passed on: pythonfmu would return fmi2Fatal
            self.log(f"doStep at t = {current_time!r} s: unexpected {type(err).__name__}: {err}", Fmi2Status.error)
            return False
        self.u, self.w, self.omega, self.X, self.Y, self.psi = u, w, omega, X, Y, psi
        self.v_left, self.v_right = v_left, v_right
        return True

    @staticmethod
    def _ground(g, B, L, eps_slide, eps_speed):
        """forces(u, w, ω) of the ground on the vehicle for the step, from the ground inputs ``g`` (in
        the order of _GROUND): the thrusts linearised about TerrainTrack's evaluation point (their
        slopes exact), the resistances and the lateral Coulomb law at (u, w, ω) itself (turntrac.coupling)."""
        T_l, T_r, dT_l, dT_r, R_l, R_r, F_T_l, F_T_r, u_lin, omega_lin = g
        x_l, x_r = -0.5 * B, 0.5 * B  # the crawlers' lateral positions
        thrust_l = coupling.linearised_thrust(T_l, dT_l, u_lin + x_l * omega_lin)
        thrust_r = coupling.linearised_thrust(T_r, dT_r, u_lin + x_r * omega_lin)
        slopes = (dT_l, dT_r)
        ground_forces = coupling.ground_forces

        def forces(u, w, omega):
            _, F, J = ground_forces(u, w, omega, thrust_l, thrust_r, B, L, F_T_l, F_T_r, R_l, R_r, eps_slide,
                                    eps_speed, slopes)
            return F, J
        return forces

    def reset(self):
        """Every variable back to its start value, not initialised: a new instance, as after fmi2Reset.

        pythonfmu 0.7.0 does not call this method: its fmi2Reset constructs a new instance of the class
        (tests/test_robustness.py). It is kept for hosts and future pythonfmu versions that call it."""
        for spec in VARIABLES:
            setattr(self, spec.name, spec.start if spec.start is not None
                    else {"Boolean": False, "Integer": 0}.get(spec.kind, 0.0))
        self._ok = False  # (writing the parameters above marked them to be checked again)


for _name in _PARAMETER_NAMES:
    setattr(VehicleDynamics, _name, _parameter_property(_name))


# --- pythonfmu 0.7.0 runs this file a second time at every fmi2Instantiate ------------------------------------
# Its findClass executes the file again in a fresh namespace (globals: this module's dict) to find the class,
# never releases the MRO lists it takes of every class found there, and releases one reference to this
# module's dict that it never took. Left alone, every instance leaks a copy of the class (some 30 kB; 1000
# instances: 25-40 MiB); with the copy freed but no reference held, the module's dict is freed after a few
# instances and the host crashes (VehicleDynamics: a segmentation fault at the 8th).
# So, in that second run only: leave nothing but the class of the first run in the namespace, and hold one
# reference to the module's dict for the one released (docs/robustness.md; tests/test_long_runs.py).
if globals() is not locals() and isinstance(globals().get("VehicleDynamics"), type):
    locals().clear()
    VehicleDynamics = globals()["VehicleDynamics"]
    globals().setdefault("_DICT_REFERENCES_RELEASED_BY_PYTHONFMU", []).append(globals())
