"""TerrainTrack: FMI 2.0 co-simulation FMU of the paper's turning traction on deep-sea sediment.

A thin wrapper: it registers the variables, moves their values to and from
:class:`turntrac.terrain.TerrainModel`, and logs refused inputs. By default the outputs come from the
soil-cell state of SPEC §10 (creep, ruts, changing speeds and loads); with ``soil_state = false`` they
are the algebraic steady formulas (paper Eqs 1-13) of the current inputs.

Bad values never reach the host as an exception (pythonfmu 0.7.0 turns one into fmi2Fatal): doStep
returns fmi2Discard and logs, with status fmi2Error, a message naming the variable, its value and its
valid range; the state and the outputs stay as they were. See docs/robustness.md.
"""

import math
from operator import attrgetter

import pythonfmu
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status
from pythonfmu.default_experiment import DefaultExperiment

try:  # the FMU's own copy of turntrac (fmu_loader.py, copied beside this file by build_fmu.py)
    from terraintrack_slave_loader import private_package
except ImportError:  # run from the source tree: the package as installed
    from contextlib import nullcontext as private_package

with private_package("turntrac"):
    from turntrac import (BASE_CASE, BASE_RADIUS, SOIL_RANGES, VEHICLE_RANGES, InputRangeError,
                          SoilParameters, crawler_speeds, reading_of)
    from turntrac.classical import RHEOLOGICAL, SOIL_MODELS
    from turntrac.coupling import IDEAL, JANOSI
    from turntrac.parameters import COUPLING_RANGES
    from turntrac.validation import check_range, check_ranges, range_table
    from turntrac.fmi_description import (FastRealAccess, VariableSpec, complete_model_description,
                                          register_variables)
    from turntrac.kinematics import R_STRAIGHT
    from turntrac.soil_cells import N_CELLS
    from turntrac.terrain import TerrainModel

#: Default of the parameter max_step [s]: the longest communication step accepted. One hour covers the
#: creep of a long stop in a few steps; a longer or non-positive step is refused (fmi2Discard).
MAX_STEP = 3600.0
_MAX_STEP_LIMIT = 1e9  # [s] largest value of max_step itself

_V_LEFT0, _V_RIGHT0 = (float(x) for x in crawler_speeds(BASE_CASE["v"], BASE_RADIUS, BASE_CASE["B"]))
_SOIL0 = SoilParameters()


def _vehicle_input(name, start):
    lo, hi, _, _, unit, desc = VEHICLE_RANGES[name]
    return VariableSpec(name, "input", "Real", start, unit, desc, lo, hi)


def _soil_parameter(name):
    lo, hi, _, _, unit, desc = SOIL_RANGES[name]
    return VariableSpec(name, "parameter", "Real", float(getattr(_SOIL0, name)), unit, desc, lo, hi)


def _out(name, unit, desc, lo=-math.inf, hi=math.inf, kind="Real"):
    return VariableSpec(name, "output", kind, None, unit if kind == "Real" else "", desc, lo, hi)


# (Plain loops here and below: a comprehension would look the names it uses up in the module's globals,
# which in pythonfmu's second run of this file may be another build's; see the end of the file.)
_SOIL_PARAMETERS, _COUPLING_PARAMETERS = [], []
for _n in SOIL_RANGES:
    _SOIL_PARAMETERS.append(_soil_parameter(_n))
for _n, _d in (("k_ideal", 1e9), ("K_shear", 0.02), ("eps_slide", 1e-3), ("eps_speed", 1e-2)):
    _lo, _hi, _, _, _unit, _desc = COUPLING_RANGES[_n]
    _COUPLING_PARAMETERS.append(VariableSpec(_n, "parameter", "Real", _d, _unit, _desc, _lo, _hi))

#: Every variable of TerrainTrack, in value-reference order.
VARIABLES = (
    _vehicle_input("v_left", _V_LEFT0),
    _vehicle_input("v_right", _V_RIGHT0),
    _vehicle_input("W", BASE_CASE["W"]),
    _vehicle_input("B", BASE_CASE["B"]),
    _vehicle_input("L", BASE_CASE["L"]),
    _vehicle_input("b", BASE_CASE["b"]),
    _vehicle_input("belt_left", _V_LEFT0),
    _vehicle_input("belt_right", _V_RIGHT0),
    _vehicle_input("w", 0.0),
    _vehicle_input("yaw_rate", (_V_RIGHT0 - _V_LEFT0) / BASE_CASE["B"]),
    VariableSpec("S0", "parameter", "Real", BASE_CASE["S0"], "m",
                 "Distance of the centroid O' behind the shape centre O'' (assumed; the paper gives none), "
                 "|S0| <= L/2", -25.0, 25.0),
    VariableSpec("mass", "parameter", "Real", 0.0, "kg",
                 "Mass in the centrifugal terms; 0 means W/g with g = 9.81 m/s2", *VEHICLE_RANGES["mass"][:2]),
    VariableSpec("as_printed", "parameter", "Boolean", False, "",
                 "false: consistent reading (default); true: the paper's equations as printed (SPEC.md)"),
    VariableSpec("soil_state", "parameter", "Boolean", True, "",
                 "true: outputs from the soil cells under each crawler (creep, ruts, history; SPEC 10); "
                 "false: the algebraic steady formulas of the current inputs"),
    VariableSpec("n_cells", "parameter", "Integer", N_CELLS, "",
                 "Soil cells per crawler (default from the convergence study), at least 2", 2, 100000),
    VariableSpec("start_undisturbed", "parameter", "Boolean", False, "",
                 "false: the soil starts in the steady state of the initial inputs; "
                 "true: from soil just loaded at the start time"),
    *_SOIL_PARAMETERS,
    VariableSpec("soil_model", "parameter", "Integer", RHEOLOGICAL, "",
                 "; ".join(f"{k} = {v}" for k, v in SOIL_MODELS.items()) + " (SPEC 12; the classical models "
                 "are algebraic: no soil state)", min(SOIL_MODELS), max(SOIL_MODELS)),
    VariableSpec("thrust_law", "parameter", "Integer", IDEAL, "",
                 f"Crawler thrust against its belt speed (coupling outputs): {IDEAL} = ideal stiff law "
                 f"(follows the commanded kinematics), {JANOSI} = Janosi-Hanamoto, limited by the sediment", 1, 2),
    *_COUPLING_PARAMETERS,
    _out("F_i", "N", "Traction force the inner crawler must exert, forward positive (paper notation)"),
    _out("F_o", "N", "Traction force the outer crawler must exert, forward positive (paper notation)"),
    _out("Z_i", "m", "Sinkage of the inner crawler (mean sinkage; the Eq 7 number as printed)", 0.0),
    _out("Z_o", "m", "Sinkage of the outer crawler (mean sinkage; the Eq 7 number as printed)", 0.0),
    _out("R_i", "N", "Motion resistance of the inner crawler, magnitude, opposing its motion", 0.0),
    _out("R_o", "N", "Motion resistance of the outer crawler, magnitude, opposing its motion", 0.0),
    _out("F_left", "N", "Traction force the left crawler must exert, forward positive"),
    _out("F_right", "N", "Traction force the right crawler must exert, forward positive"),
    _out("Z_left", "m", "Sinkage of the left crawler (mean sinkage; the Eq 7 number as printed)", 0.0),
    _out("Z_right", "m", "Sinkage of the right crawler (mean sinkage; the Eq 7 number as printed)", 0.0),
    _out("R_left", "N", "Motion resistance of the left crawler, magnitude, opposing its motion", 0.0),
    _out("R_right", "N", "Motion resistance of the right crawler, magnitude, opposing its motion", 0.0),
    _out("rut_left", "m", "Depth of the rut left behind the left crawler, p*J(L/|v_left|)", 0.0),
    _out("rut_right", "m", "Depth of the rut left behind the right crawler, p*J(L/|v_right|)", 0.0),
    _out("F_T_left", "N/m", "Pushing resistance per metre of the left crawler, Eq (6)", 0.0),
    _out("F_T_right", "N/m", "Pushing resistance per metre of the right crawler, Eq (6)", 0.0),
    _out("s0", "m", "Forward shift of the crawlers' poles (points of zero lateral slip), clamped to +-L/2"),
    _out("M_r", "N.m", "Resisting moment I of the lateral pushing resistance, Eq (11)", 0.0),
    _out("F_cx", "N", "Centrifugal force component away from the turn centre, Eq (9)", 0.0),
    _out("F_cy", "N", "Centrifugal force component, rearward positive, Eq (10)"),
    _out("v", "m/s", "Speed of the shape centre, (v_left + v_right)/2"),
    _out("omega", "rad/s", "Yaw rate, (v_right - v_left)/B, positive counter-clockwise (left turn)"),
    _out("r_turn", "m", f"Signed turning radius r' = v/omega, positive with the turn centre on the left; "
         f"{R_STRAIGHT:g} m on a straight line", -R_STRAIGHT, R_STRAIGHT),
    _out("curvature", "1/m", "Signed path curvature 1/r', 0 on a straight line"),
    _out("p", "Pa", "Ground pressure of each crawler, W/(2bL)", 0.0),
    _out("F_available", "N", "Largest traction the sediment carries per crawler, bL(c + p tan(phi))", 0.0),
    _out("left_inner", "", "true when the left crawler is the inner one", kind="Boolean"),
    _out("lateral_feasible", "", "true when the lateral resistance can hold the turn (|s0| <= L/2)", kind="Boolean"),
    _out("traction_feasible", "", "true when both required tractions are within F_available", kind="Boolean"),
    _out("feasible", "", "true when the steady turn is laterally feasible and the traction available",
         kind="Boolean"),
    # coupling outputs (SPEC 11): forces on the vehicle at the body velocities and belt speeds given
    _out("thrust_left", "N", "Thrust of the left crawler from its slip against the belt speed, forward positive"),
    _out("thrust_right", "N", "Thrust of the right crawler from its slip against the belt speed, forward positive"),
    _out("resist_left", "N", "Motion resistance force on the left crawler, forward positive: -R_left sat(u/eps_speed)"),
    _out("resist_right", "N", "Motion resistance force on the right crawler, forward positive: -R_right sat(u/eps_speed)"),
    _out("F_lat_left", "N", "Lateral force of the pushing resistance on the left crawler, to the right positive"),
    _out("F_lat_right", "N", "Lateral force of the pushing resistance on the right crawler, to the right positive"),
    _out("M_lat", "N.m", "Yaw moment of the lateral pushing resistance about the shape centre, counter-clockwise"),
    _out("Fx", "N", "Total lateral ground force on the vehicle, to the right positive"),
    _out("Fy", "N", "Total longitudinal ground force on the vehicle, forward positive"),
    _out("Mz", "N.m", "Total ground yaw moment about the shape centre, counter-clockwise positive"),
    _out("u_lin", "m/s", "Forward velocity at which the thrusts and forces were evaluated (the inputs)"),
    _out("w_lin", "m/s", "Lateral velocity at which the thrusts and forces were evaluated (the input w)"),
    _out("omega_lin", "rad/s", "Yaw rate at which the thrusts and forces were evaluated (the input yaw_rate)"),
    _out("dthrust_left", "N.s/m", "Slope of the left thrust in the left crawler's ground speed, dT/du "
         "(the vehicle linearises the thrust across its step)"),
    _out("dthrust_right", "N.s/m", "Slope of the right thrust in the right crawler's ground speed, dT/du"),
    # last, so that the value references of the variables above stay as they were
    VariableSpec("max_step", "parameter", "Real", MAX_STEP, "s",
                 "Longest communication step size accepted; a doStep with a step size outside (0, max_step] "
                 "is refused with fmi2Discard", 0.0, _MAX_STEP_LIMIT),
)

_COUPLING_INPUTS = ("belt_left", "belt_right", "w", "yaw_rate")
_COUPLING_OUTPUTS = ("thrust_left", "thrust_right", "resist_left", "resist_right", "F_lat_left", "F_lat_right",
                     "M_lat", "Fx", "Fy", "Mz", "u_lin", "w_lin", "omega_lin", "dthrust_left", "dthrust_right")
_INPUTS, _OUTPUTS = [], []
for _s in VARIABLES:
    if _s.causality == "input" and _s.name not in _COUPLING_INPUTS:
        _INPUTS.append(_s.name)
    elif _s.causality == "output" and _s.name not in _COUPLING_OUTPUTS:
        _OUTPUTS.append(_s)
_INPUTS, _OUTPUTS = tuple(_INPUTS), tuple(_OUTPUTS)
_REAL_OUTPUTS = tuple(s.name for s in _OUTPUTS if s.kind == "Real")
_BOOLEAN_OUTPUTS = tuple(s.name for s in _OUTPUTS if s.kind == "Boolean")
_ALL_REAL_OUTPUTS = _REAL_OUTPUTS + _COUPLING_OUTPUTS  # in the order _publish computes them
_INPUT_TABLE = range_table(VEHICLE_RANGES, _INPUTS + _COUPLING_INPUTS)
_GET_ALL_INPUTS = attrgetter(*_INPUTS, *_COUPLING_INPUTS)
_GET_REAL_OUTPUTS, _GET_BOOLEAN_OUTPUTS = attrgetter(*_REAL_OUTPUTS), attrgetter(*_BOOLEAN_OUTPUTS)
_N_CELLS_RANGE = next((s.min, s.max) for s in VARIABLES if s.name == "n_cells")


class _NotFinite(ValueError):
    """A step of valid inputs gave a non-finite output: the step is refused, the state kept."""


class TerrainTrack(FastRealAccess, Fmi2Slave):
    """Turning traction of a twin-crawler vehicle on rheological deep-sea sediment (Xu, Rao, Ma)."""

    author = "Deep-sea crawler co-simulation team"
    description = ("Turning traction, sinkage and resistances of the inner and outer crawler of a tracked "
                   "mining vehicle on rheological deep-sea sediment (Xu, Rao, Ma), FMI 2.0 co-simulation")
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        register_variables(self, VARIABLES, pythonfmu)
        self._model = None  # the TerrainModel, made when initialisation ends

    def to_xml(self, model_options=dict()):
        return complete_model_description(super().to_xml(model_options), VARIABLES)

    # --- the model -------------------------------------------------------------------------------
    def _new_model(self):
        mass = float(self.mass)
        soil = SoilParameters(**{n: float(getattr(self, n)) for n in SOIL_RANGES})
        check_range("thrust_law", float(self.thrust_law), 1, 2)
        check_range("soil_model", float(self.soil_model), min(SOIL_MODELS), max(SOIL_MODELS))
        for name, (lo, hi, lo_open, hi_open, unit, _) in COUPLING_RANGES.items():
            check_range(name, float(getattr(self, name)), lo, hi, lo_open, hi_open, unit)
        return TerrainModel(soil, reading_of(bool(self.as_printed)), float(self.S0),
                            mass=None if mass == 0.0 else mass, soil_state=bool(self.soil_state),
                            n_cells=int(self.n_cells), start_undisturbed=bool(self.start_undisturbed),
                            thrust_law=int(self.thrust_law), k_ideal=float(self.k_ideal),
                            K_shear=float(self.K_shear), eps_slide=float(self.eps_slide),
                            eps_speed=float(self.eps_speed), soil_model=int(self.soil_model))

    def _checked_inputs(self):
        """(vehicle inputs, coupling inputs) as floats, every one checked against its range in one pass."""
        values = check_ranges(_INPUT_TABLE, tuple(map(float, _GET_ALL_INPUTS(self))))
        return values[:6], values[6:]

    def _publish(self, model, result, inputs, coupling):
        """Write the steady/soil outputs and the coupling forces at the coupling inputs ``coupling``
        for the vehicle inputs ``inputs`` (both checked by :meth:`_checked_inputs`).

        Every value is computed and checked finite before the first is written: a refused step leaves
        all outputs as they were."""
        W, B, L, b = inputs[2:6]
        per, (Fx, Fy, Mz), _ = model.ground_forces(result, *coupling, W, B, L, b, jacobian=False)
        (T_l, r_l, f_l, m_l, dT_l), (T_r, r_r, f_r, m_r, dT_r) = per
        values = _GET_REAL_OUTPUTS(result) + (T_l, T_r, r_l, r_r, f_l, f_r, m_l + m_r, Fx, Fy, Mz, result.v,
                                              coupling[2], coupling[3], dT_l, dT_r)
        if not math.isfinite(sum(values)):  # (no sum of these outputs comes near overflow)
            name, value = next((n, x) for n, x in zip(_ALL_REAL_OUTPUTS, values)
                               if not math.isfinite(x))
            raise _NotFinite(f"output {name} = {float(value)!r} is not finite at the inputs "
                             + ", ".join(f"{n} = {x!r}" for n, x in zip(_INPUTS + _COUPLING_INPUTS,
                                                                         inputs + tuple(coupling)))
                             + "; the step is refused and the state kept")
        d = self.__dict__
        # (one operating point of the soil state gives Python floats and bools; the steady formulas 0-d arrays)
        scalar = type(result.v) is float
        d.update(zip(_ALL_REAL_OUTPUTS, values if scalar else map(float, values)))
        booleans = _GET_BOOLEAN_OUTPUTS(result)
        d.update(zip(_BOOLEAN_OUTPUTS, booleans if scalar else map(bool, booleans)))

    def _refused(self, err, suffix=""):
        """A refused value: its message (variable, value, valid range) logged with status fmi2Error."""
        self.log(str(err) + suffix, Fmi2Status.error)
        return False

    def _failed(self, where, err):
        """An unexpected exception: logged, never passed on (pythonfmu would return fmi2Fatal)."""
        self.log(f"{where}: unexpected {type(err).__name__}: {err}", Fmi2Status.error)
        return False

    def _check_parameters(self):
        """Ranges of the parameters that the model does not check itself."""
        check_range("max_step", float(self.max_step), 0.0, _MAX_STEP_LIMIT, lo_open=True, unit="s")
        n, (lo, hi) = int(self.n_cells), _N_CELLS_RANGE
        if not lo <= n <= hi:
            raise InputRangeError(f"n_cells = {n} is outside its valid range [{lo:g}, {hi:g}]")

    def _check_step(self, current_time, step_size):
        max_step = self.max_step
        if math.isfinite(current_time) and 0.0 < max_step <= _MAX_STEP_LIMIT and 0.0 < step_size <= max_step:
            return
        check_range("current communication point", float(current_time), unit="s")
        max_step = check_range("max_step", float(max_step), 0.0, _MAX_STEP_LIMIT, lo_open=True, unit="s")
        check_range("step size", float(step_size), 0.0, max_step, lo_open=True, unit="s")

    def _start(self):
        """Check the parameters and the inputs, start the soil state and publish the outputs."""
        self._check_parameters()
        model = self._new_model()
        inputs, coupling = self._checked_inputs()
        self._publish(model, model.start(*inputs), inputs, coupling)
        self._model = model

    # --- FMI -------------------------------------------------------------------------------------
    def enter_initialization_mode(self):
        """Outputs from the values set so far, already in initialisation mode: some masters (OSP's
        libcosim) copy connected outputs to inputs before initialisation ends. Nothing is kept and
        nothing is reported: exitInitializationMode checks and starts again with the final values."""
        try:
            self._start()
        except Exception:  # refused values are reported when initialisation ends
            pass
        self._model = None

    def exit_initialization_mode(self):
        """Check the parameters and start the soil state from the initial inputs (outputs at t = 0).

        pythonfmu 0.7.0 ignores the return value and turns an exception into fmi2Fatal, so a refused
        value cannot make exitInitializationMode return fmi2Error: it returns fmi2OK, the message is
        logged with status fmi2Error, and every doStep returns fmi2Discard with the message until the
        values are valid."""
        self._model = None
        try:
            self._start()
        except (InputRangeError, ValueError) as err:
            self._refused(err, "; refused at initialisation: doStep returns fmi2Discard until it is valid")
        except Exception as err:
            self._failed("exitInitializationMode", err)

    def do_step(self, current_time, step_size):
        """One step; fmi2Discard (False) with a logged message for anything refused or unexpected.

        A refused step changes neither the soil state nor any output."""
        try:
            self._check_step(current_time, step_size)
            if self._model is None:  # not started: the initial inputs or parameters were refused
                self._start()
                return True
            inputs, coupling = self._checked_inputs()  # before the soil state moves
            model = self._model
            model.checkpoint()
            try:
                self._publish(model, model.step(step_size, *inputs, checked=True), inputs, coupling)
            except Exception:
                model.rollback()  # the state as before the step
                raise
        except (InputRangeError, ValueError) as err:
            return self._refused(err)
        except Exception as err:
            return self._failed(f"doStep at t = {current_time!r} s", err)
        return True

    def reset(self):
        """Every variable back to its start value and no soil state: a new instance, as after fmi2Reset.

        pythonfmu 0.7.0 does not call this method: its fmi2Reset constructs a new instance of the class
        (tests/test_robustness.py). It is kept for hosts and future pythonfmu versions that call it."""
        for spec in VARIABLES:
            setattr(self, spec.name, spec.start if spec.start is not None
                    else {"Boolean": False, "Integer": 0}.get(spec.kind, 0.0))
        self._model = None

    # FMU state: the registered variables (pythonfmu) plus the soil cells
    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        model = getattr(self, "_model", None)
        state["_soil_cells"] = None if model is None else model.get_state()
        state["_started"] = model is not None
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        cells, started = state.pop("_soil_cells", None), state.pop("_started", False)
        super()._set_fmu_state(state)
        if started:
            self._model = self._new_model()
            self._model.set_state(cells)
        else:
            self._model = None


# --- pythonfmu 0.7.0 runs this file a second time at every fmi2Instantiate ------------------------------------
# Its findClass executes the file again in a fresh namespace (globals: this module's dict) to find the class,
# never releases the MRO lists it takes of every class found there, and releases one reference to this
# module's dict that it never took. Left alone, every instance leaks a copy of the class (some 30 kB; 1000
# instances: 25-40 MiB); with the copy freed but no reference held, the module's dict is freed after a few
# instances and the host crashes (VehicleDynamics: a segmentation fault at the 8th).
# So, in that second run only: leave nothing but the class of the first run in the namespace, and hold one
# reference to the module's dict for the one released (docs/robustness.md; tests/test_long_runs.py).
if globals() is not locals() and isinstance(globals().get("TerrainTrack"), type):
    locals().clear()
    TerrainTrack = globals()["TerrainTrack"]
    globals().setdefault("_DICT_REFERENCES_RELEASED_BY_PYTHONFMU", []).append(globals())
