"""Issue 5 (points 1c, 3, 5): both FMUs pass fmutool's checks; bad input of every kind is refused with
fmi2Discard and a message naming the variable, its value and its valid range, never with a NaN output
or fmi2Fatal, and leaves the state as it was; fmi2Reset makes the instance usable again; the same inputs
give bit-identical outputs (fresh instances, FMU state round trips).

Facts of pythonfmu 0.7.0 found here by experiment (docs/robustness.md):

* an exception in the Python code gives fmi2Fatal and kills the instance, so the wrappers catch all;
* ``do_step`` returning False gives fmi2Discard; nothing the Python code does gives fmi2Error;
* the return value of ``exit_initialization_mode`` is ignored: exitInitializationMode returns fmi2OK
  even when a parameter is refused; the refusal is logged (status fmi2Error) and every doStep returns
  fmi2Discard with the message until the value is valid (or after fmi2Reset);
* fmi2Reset calls no Python method: it constructs a new instance of the slave class, with the start
  values of every variable.

The FMUs run inside this Python process (pythonfmu uses the running interpreter), so their slave modules
are in ``sys.modules`` and a test can make the model raise, to check what an unexpected exception does.
"""

import importlib.util
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.fmi1 import FMICallException

from harness.master import Instance

ROOT = Path(__file__).resolve().parents[1]
NAN, INF = math.nan, math.inf
OK, DISCARD, ERROR, FATAL = 0, 2, 3, 4
INIT_SUFFIX = "; refused at initialisation: doStep returns fmi2Discard until it is valid"

TT_INPUTS = ("v_left", "v_right", "W", "B", "L", "b", "belt_left", "belt_right", "w", "yaw_rate")
VD_INPUTS = ("thrust_left", "thrust_right", "dthrust_left", "dthrust_right", "R_left", "R_right", "F_T_left",
             "F_T_right", "u_lin", "omega_lin")
#: VehicleDynamics driven like a crawler in a turn: forces and a stable (negative) Jacobian
VD_DRIVE = dict(thrust_left=3000.0, thrust_right=5000.0, dthrust_left=-1e5, dthrust_right=-1e5, R_left=2000.0,
                R_right=2500.0, F_T_left=12900.0, F_T_right=12950.0, u_lin=0.5, omega_lin=0.1)


@pytest.fixture
def fmus(fmu_path, vd_path):
    return {"tt": fmu_path, "vd": vd_path}


@pytest.fixture
def start(fmus):
    """start(kind, parameters={}, inputs={}) -> an Instance initialised with those values, closed at the end."""
    made = []

    def make(kind, parameters=None, inputs=None):
        inst = Instance(kind, fmus[kind])
        made.append(inst)
        inst.instantiate()
        initialise(inst, parameters, inputs)
        return inst

    yield make
    for inst in made:
        inst.close()


def initialise(inst, parameters=None, inputs=None):
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(dict(parameters or {}))
    inst.set(dict(inputs if inputs is not None else (VD_DRIVE if inst.name == "vd" else {})))
    inst.fmu.exitInitializationMode()


def step(inst, t, h):
    """doStep's status (0 OK, 2 Discard, ...)."""
    try:
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    except FMICallException as err:
        return err.status
    return OK


def outputs(inst):
    """Every output, Real and Boolean, in value-reference order."""
    real = [v.valueReference for v in inst.md.modelVariables if v.causality == "output" and v.type == "Real"]
    boolean = [v.valueReference for v in inst.md.modelVariables if v.causality == "output" and v.type == "Boolean"]
    return list(inst.fmu.getReal(real)) + list(inst.fmu.getBoolean(boolean))


def errors(inst):
    return [m for s, m in inst.messages if s == ERROR]


def assert_finite(values):
    assert all(math.isfinite(x) for x in values), values


def assert_no_fatal(inst):
    assert not [m for s, m in inst.messages if s == FATAL], inst.messages


def refused(inst, t, h, message):
    """doStep is refused with fmi2Discard and ``message`` (exactly); outputs unchanged and finite."""
    before = outputs(inst)
    assert step(inst, t, h) == DISCARD
    assert errors(inst)[-1] == message, inst.messages
    assert outputs(inst) == before
    assert_finite(before)
    assert_no_fatal(inst)


def stepped(start, kind, n, h=0.1, parameters=None, inputs=None):
    """Outputs of a fresh instance after each of n steps."""
    inst = start(kind, parameters, inputs)
    res = []
    for k in range(n):
        assert step(inst, k * h, h) == OK, inst.messages
        res.append(outputs(inst))
    return res


# --- 1c: the second validator -----------------------------------------------------------------------

def _fmutool():
    exe = Path(sys.executable).parent / "fmutool"
    return str(exe) if exe.exists() else shutil.which("fmutool")


@pytest.mark.parametrize("kind", ["tt", "vd"])
def test_fmutool_check_passes(fmus, kind):
    exe = _fmutool()
    if exe is None:
        pytest.skip("fmutool (fmu-manipulation-toolbox) is not installed")
    done = subprocess.run([exe, "-input", str(fmus[kind]), "-check"], capture_output=True, text=True, timeout=300)
    out = done.stdout + done.stderr
    assert done.returncode == 0, out
    assert "This FMU seems to be compliant with FMI-2.0." in out, out
    assert "No semantic error against the FMI-2 standard." in out, out
    assert "semantic error(s)" not in out and not any(line.startswith(("ERROR", "CRITICAL"))
                                                      for line in out.splitlines()), out


# --- 3: bad inputs (after initialisation: refused by the step, the state kept) -----------------------------

@pytest.mark.parametrize("value", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", TT_INPUTS)
def test_terrain_non_finite_input_is_refused_and_the_state_kept(start, name, value):
    inst = start("tt")
    good = inst.fmu.getReal([inst.vr(name)])[0]
    inst.set({name: value})
    before = outputs(inst)
    assert step(inst, 0.0, 0.1) == DISCARD
    message = errors(inst)[-1]
    assert message.startswith(f"{name} = {value!r} ") and " is outside its valid range " in message, message
    assert outputs(inst) == before
    assert_finite(before)
    assert_no_fatal(inst)
    inst.set({name: good})  # corrected, the same step is taken as if nothing had happened
    assert step(inst, 0.0, 0.1) == OK
    assert outputs(inst) == stepped(start, "tt", 1)[0]


@pytest.mark.parametrize("value", [NAN, INF, -INF], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("name", VD_INPUTS)
def test_vehicle_non_finite_input_is_refused_and_the_state_kept(start, name, value):
    inst = start("vd")
    inst.set({name: value})
    before = outputs(inst)
    assert step(inst, 0.0, 0.01) == DISCARD
    message = errors(inst)[-1]
    assert message.startswith(f"{name} = {value!r} ") and " is outside its valid range " in message, message
    assert outputs(inst) == before
    assert_finite(before)
    assert_no_fatal(inst)
    inst.set({name: VD_DRIVE[name]})
    assert step(inst, 0.0, 0.01) == OK
    assert outputs(inst) == stepped(start, "vd", 1, h=0.01)[0]


TT_BAD_INPUTS = [
    ("W", 0.0, "W = 0.0 N is outside its valid range (0, 1e+08] N"),
    ("W", -1.0, "W = -1.0 N is outside its valid range (0, 1e+08] N"),
    ("B", 0.0, "B = 0.0 m is outside its valid range (0, 50] m"),
    ("B", -2.4, "B = -2.4 m is outside its valid range (0, 50] m"),
    ("L", 0.0, "L = 0.0 m is outside its valid range (0, 50] m"),
    ("L", -3.3, "L = -3.3 m is outside its valid range (0, 50] m"),
    ("b", 0.0, "b = 0.0 m is outside its valid range (0, 10] m"),
    ("b", -1.0, "b = -1.0 m is outside its valid range (0, 10] m"),
    ("v_left", 150.0, "v_left = 150.0 m/s is outside its valid range [-100, 100] m/s"),
    ("belt_right", -101.0, "belt_right = -101.0 m/s is outside its valid range [-100, 100] m/s"),
    ("yaw_rate", 1e3, "yaw_rate = 1000.0 rad/s is outside its valid range [-100, 100] rad/s"),
    # a shorter contact length puts the centroid (S0 = 0.2 m) outside the footprint
    ("L", 0.3, "S0 = 0.2 m is outside its valid range [-L/2, L/2] = [-0.15, 0.15] m"),
]


@pytest.mark.parametrize("name, value, message", TT_BAD_INPUTS, ids=[f"{n}={v:g}" for n, v, _ in TT_BAD_INPUTS])
def test_terrain_out_of_range_input_is_refused_with_its_range(start, name, value, message):
    inst = start("tt")
    inst.set({name: value})
    refused(inst, 0.0, 0.1, message)


VD_BAD_INPUTS = [
    ("thrust_left", 2e12, "thrust_left = 2000000000000.0 N is outside its valid range [-1e+12, 1e+12] N"),
    ("dthrust_right", -5e12, "dthrust_right = -5000000000000.0 N.s/m is outside its valid range "
                             "[-1e+12, 1e+12] N.s/m"),
    ("R_left", -1.0, "R_left = -1.0 N is outside its valid range [0, 1e+12] N"),
    ("F_T_right", -5.0, "F_T_right = -5.0 N/m is outside its valid range [0, 1e+12] N/m"),
    ("u_lin", 150.0, "u_lin = 150.0 m/s is outside its valid range [-100, 100] m/s"),
    ("omega_lin", -101.0, "omega_lin = -101.0 rad/s is outside its valid range [-100, 100] rad/s"),
]


@pytest.mark.parametrize("name, value, message", VD_BAD_INPUTS, ids=[f"{n}={v:g}" for n, v, _ in VD_BAD_INPUTS])
def test_vehicle_out_of_range_input_is_refused_with_its_range(start, name, value, message):
    inst = start("vd")
    inst.set({name: value})
    refused(inst, 0.0, 0.01, message)


def test_bad_initial_input_is_logged_at_initialisation_and_refused_until_corrected(start):
    inst = start("tt", inputs={"W": -1.0})  # exitInitializationMode returned fmi2OK (pythonfmu 0.7.0)
    message = "W = -1.0 N is outside its valid range (0, 1e+08] N"
    assert errors(inst) == [message + INIT_SUFFIX]
    refused(inst, 0.0, 0.1, message)
    refused(inst, 0.0, 0.1, message)  # every step, until corrected
    inst.set({"W": 225e3})
    assert step(inst, 0.0, 0.1) == OK  # the soil starts from the first valid inputs
    assert_finite(outputs(inst))


# --- 3: bad parameters (refused when initialisation ends; usable again after fmi2Reset) ----------------------

TT_BAD_PARAMETERS = [
    ("S0", 2.0, "S0 = 2.0 m is outside its valid range [-L/2, L/2] = [-1.65, 1.65] m"),
    ("S0", -1.7, "S0 = -1.7 m is outside its valid range [-L/2, L/2] = [-1.65, 1.65] m"),
    ("S0", NAN, "S0 = nan m is outside its valid range (-inf, inf) m"),
    ("mass", -1.0, "mass = -1.0 kg is outside its valid range [0, 1e+07] kg"),
    ("E1_tilde", 0.0, "E1_tilde = 0.0 Pa/m is outside its valid range (0, inf) Pa/m"),
    ("E2_tilde", -1.0, "E2_tilde = -1.0 Pa/m is outside its valid range (0, inf) Pa/m"),
    ("eta_tilde", INF, "eta_tilde = inf Pa.s/m is outside its valid range (0, inf) Pa.s/m"),
    ("E1", -690.0, "E1 = -690.0 Pa/m is outside its valid range [0, inf) Pa/m"),
    ("E3", NAN, "E3 = nan Pa/m2 is outside its valid range [0, inf) Pa/m2"),
    ("M1", 0.5, "M1 = 0.5 1 is outside its valid range [-6, 0] 1"),
    ("M2", -7.0, "M2 = -7.0 1 is outside its valid range [-6, 0] 1"),
    ("a_T", -1.0, "a_T = -1.0 N/m2 is outside its valid range [0, inf) N/m2"),
    ("c_T", 0.0, "c_T = 0.0 N/m is outside its valid range (0, inf) N/m"),
    ("c", -6.2e3, "c = -6200.0 Pa is outside its valid range [0, inf) Pa"),
    ("phi", 2.0, "phi = 2.0 rad is outside its valid range [0, 1.5708) rad"),
    ("phi", -0.1, "phi = -0.1 rad is outside its valid range [0, 1.5708) rad"),
    ("n_cells", 1, "n_cells = 1 is outside its valid range [2, 100000]"),
    ("n_cells", 200000, "n_cells = 200000 is outside its valid range [2, 100000]"),
    ("thrust_law", 3, "thrust_law = 3.0 is outside its valid range [1, 2]"),
    ("k_ideal", 0.0, "k_ideal = 0.0 N.s/m is outside its valid range (0, 1e+15] N.s/m"),
    ("eps_speed", -1e-2, "eps_speed = -0.01 m/s is outside its valid range (0, 10] m/s"),
    ("max_step", 0.0, "max_step = 0.0 s is outside its valid range (0, 1e+09] s"),
    ("max_step", NAN, "max_step = nan s is outside its valid range (0, 1e+09] s"),
]

VD_BAD_PARAMETERS = [
    ("W", 0.0, "W = 0.0 N is outside its valid range (0, 1e+08] N"),
    ("W", -225e3, "W = -225000.0 N is outside its valid range (0, 1e+08] N"),
    ("B", 0.0, "B = 0.0 m is outside its valid range (0, 50] m"),
    ("L", -1.0, "L = -1.0 m is outside its valid range (0, 50] m"),
    ("S0", 2.0, "S0 = 2.0 m is outside its valid range [-L/2, L/2] = [-1.65, 1.65] m"),
    ("S0", 30.0, "S0 = 30.0 m is outside its valid range [-25, 25] m"),
    ("mass", -1.0, "mass = -1.0 kg is outside its valid range [0, 1e+07] kg"),
    ("I_G", NAN, "I_G = nan kg.m2 is outside its valid range [0, 1e+10] kg.m2"),
    ("u0", INF, "u0 = inf m/s is outside its valid range [-100, 100] m/s"),
    ("X0", NAN, "X0 = nan m is outside its valid range (-inf, inf) m"),
    ("psi0", -INF, "psi0 = -inf rad is outside its valid range (-inf, inf) rad"),
    ("n_sub", 0, "n_sub = 0.0 is outside its valid range [1, 100000]"),
    ("max_step", -1.0, "max_step = -1.0 s is outside its valid range (0, 1e+06] s"),
]


def _ids(table):
    return [f"{n}={v:g}" for n, v, _ in table]


@pytest.mark.parametrize("kind, name, value, message",
                         [("tt", *row) for row in TT_BAD_PARAMETERS] + [("vd", *row) for row in VD_BAD_PARAMETERS],
                         ids=[f"tt-{i}" for i in _ids(TT_BAD_PARAMETERS)] + [f"vd-{i}" for i in _ids(VD_BAD_PARAMETERS)])
def test_bad_parameter_is_refused_at_initialisation_and_reset_recovers(start, kind, name, value, message):
    h = 0.1 if kind == "tt" else 0.01
    inst = start(kind, parameters={name: value})  # exitInitializationMode: fmi2OK, the refusal logged
    assert errors(inst) == [message + INIT_SUFFIX], inst.messages
    refused(inst, 0.0, h, message)
    refused(inst, 0.0, h, message)
    assert inst.fmu.reset() == OK  # fmi2Reset: every variable at its start value again
    initialise(inst)
    assert [step(inst, k * h, h) for k in range(3)] == [OK] * 3, inst.messages
    fresh = stepped(start, kind, 3, h)
    assert outputs(inst) == fresh[-1]


@pytest.mark.parametrize("name, bad, good, message", [
    ("S0", 2.0, 0.4, "S0 = 2.0 m is outside its valid range [-L/2, L/2] = [-1.65, 1.65] m"),
    ("n_sub", 0, 3, "n_sub = 0.0 is outside its valid range [1, 100000]"),
])
def test_vehicle_parameter_written_after_initialisation_is_checked_again(start, name, bad, good, message):
    # VehicleDynamics checks its parameters when initialisation ends and again only after one is written
    # (fmi2SetReal/Integer, fmi2SetFMUstate): a bad value is refused at every doStep until corrected
    inst = start("vd")
    assert step(inst, 0.0, 0.01) == OK
    inst.set({name: bad})
    refused(inst, 0.01, 0.01, message)
    refused(inst, 0.01, 0.01, message)
    inst.set({name: good})  # corrected: the step is taken with the new value, from the state kept
    assert step(inst, 0.01, 0.01) == OK, inst.messages
    ref = start("vd")
    assert step(ref, 0.0, 0.01) == OK
    ref.set({name: good})
    assert step(ref, 0.01, 0.01) == OK
    assert outputs(inst) == outputs(ref)
    assert outputs(inst) != stepped(start, "vd", 2, h=0.01)[-1]  # the new value was used


# --- 3: step sizes --------------------------------------------------------------------------------------

STEP_CASES = [("tt", h, 3600.0) for h in (0.0, -0.1, NAN, INF, -INF, 3600.5, 1e6)] + \
             [("vd", h, 1.0) for h in (0.0, -0.01, NAN, INF, 1.5, 3600.0)]


@pytest.mark.parametrize("kind, h, max_step", STEP_CASES, ids=[f"{k}-h={h:g}" for k, h, _ in STEP_CASES])
def test_step_size_outside_zero_to_max_step_is_refused(start, kind, h, max_step):
    inst = start(kind)
    refused(inst, 0.0, h, f"step size = {h!r} s is outside its valid range (0, {max_step:g}] s")
    good = 0.1 if kind == "tt" else 0.01
    assert step(inst, 0.0, good) == OK  # the state was kept: the same as a fresh instance
    assert outputs(inst) == stepped(start, kind, 1, good)[0]


@pytest.mark.parametrize("kind", ["tt", "vd"])
def test_non_finite_communication_point_is_refused(start, kind):
    inst = start(kind)
    refused(inst, NAN, 0.01, "current communication point = nan s is outside its valid range (-inf, inf) s")


@pytest.mark.parametrize("kind, max_step", [("tt", 3600.0), ("vd", 1.0)])
def test_a_step_of_max_step_is_taken_and_max_step_is_a_parameter(start, kind, max_step):
    inst = start(kind)
    assert step(inst, 0.0, max_step) == OK
    assert_finite(outputs(inst))
    longer = start(kind, parameters={"max_step": 4 * max_step})
    assert step(longer, 0.0, 3 * max_step) == OK
    assert_finite(outputs(longer))
    refused(longer, 3 * max_step, 5 * max_step,
            f"step size = {5 * max_step!r} s is outside its valid range (0, {4 * max_step:g}] s")


def test_default_max_step_is_declared(fmus):
    from fmpy import read_model_description

    for kind, default in (("tt", 3600.0), ("vd", 1.0)):
        var = {v.name: v for v in read_model_description(str(fmus[kind])).modelVariables}["max_step"]
        assert var.causality == "parameter" and var.unit == "s" and float(var.start) == default


# --- 3: unexpected exceptions inside the model: logged, fmi2Discard, never fmi2Fatal ---------------------

def _slave_module(name):
    module = sys.modules.get(name)
    assert module is not None, f"{name} is not imported: the FMU does not run in this interpreter"
    return module


def test_terrain_unexpected_exception_in_a_step_is_a_discard_and_the_state_is_rolled_back(start, monkeypatch):
    inst = start("tt")
    TerrainModel = _slave_module("terraintrack_slave").TerrainModel
    real_step = TerrainModel.step

    def broken(self, *args, **kwargs):
        real_step(self, *args, **kwargs)  # the soil state moves, then the model fails
        raise RuntimeError("boom")

    changed = {"v_left": 0.0, "v_right": 0.0, "W": 2.5e5}  # a stop under more load: the soil creeps
    inst.set(changed)
    monkeypatch.setattr(TerrainModel, "step", broken)
    refused(inst, 0.0, 10.0, "doStep at t = 0.0 s: unexpected RuntimeError: boom")
    monkeypatch.setattr(TerrainModel, "step", real_step)
    assert step(inst, 0.0, 10.0) == OK
    fresh = start("tt")
    fresh.set(changed)
    assert step(fresh, 0.0, 10.0) == OK
    assert outputs(inst) == outputs(fresh)  # the soil state was put back


def test_terrain_non_finite_output_is_a_discard(start, monkeypatch):
    inst = start("tt")
    TerrainModel = _slave_module("terraintrack_slave").TerrainModel
    real = TerrainModel.ground_forces

    def nan_fx(self, *args, **kwargs):
        per, (Fx, Fy, Mz), jac = real(self, *args, **kwargs)
        return per, (NAN, Fy, Mz), jac

    monkeypatch.setattr(TerrainModel, "ground_forces", nan_fx)
    assert step(inst, 0.0, 0.1) == DISCARD
    assert errors(inst)[-1].startswith("output Fx = nan is not finite at the inputs v_left = 0.6"), inst.messages
    assert errors(inst)[-1].endswith("; the step is refused and the state kept")
    assert_finite(outputs(inst))
    monkeypatch.setattr(TerrainModel, "ground_forces", real)
    assert step(inst, 0.0, 0.1) == OK
    assert outputs(inst) == stepped(start, "tt", 1)[0]


def test_terrain_unexpected_exception_at_initialisation(start, monkeypatch):
    TerrainModel = _slave_module("terraintrack_slave").TerrainModel
    real = TerrainModel.start
    monkeypatch.setattr(TerrainModel, "start", lambda self, *a: 1 / 0)
    inst = start("tt")
    assert errors(inst) == ["exitInitializationMode: unexpected ZeroDivisionError: division by zero"]
    refused(inst, 0.0, 0.1, "doStep at t = 0.0 s: unexpected ZeroDivisionError: division by zero")
    monkeypatch.setattr(TerrainModel, "start", real)
    assert step(inst, 0.0, 0.1) == OK  # started now, from these inputs
    assert_finite(outputs(inst))


def test_vehicle_unexpected_exception_and_non_finite_state_are_discards(start, monkeypatch):
    inst = start("vd")
    vehicle = _slave_module("vehicledynamics_slave").vehicle
    real = vehicle.step_nonlinear
    monkeypatch.setattr(vehicle, "step_nonlinear", lambda *a, **k: [][1])
    refused(inst, 0.0, 0.01, "doStep at t = 0.0 s: unexpected IndexError: list index out of range")
    monkeypatch.setattr(vehicle, "step_nonlinear", lambda *a, **k: [NAN] + list(real(*a, **k))[1:])
    assert step(inst, 0.0, 0.01) == DISCARD
    assert errors(inst)[-1].startswith("the step of 0.01 s gave a non-finite state {'u': nan, ")
    assert_finite(outputs(inst))
    monkeypatch.setattr(vehicle, "step_nonlinear", real)
    assert step(inst, 0.0, 0.01) == OK
    assert outputs(inst) == stepped(start, "vd", 1, h=0.01)[0]
    assert_no_fatal(inst)


# --- 3: fmi2Reset ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind, module, cls", [("tt", "terraintrack_slave", "TerrainTrack"),
                                               ("vd", "vehicledynamics_slave", "VehicleDynamics")])
def test_fmi2reset_constructs_a_new_python_instance_and_calls_no_reset_method(start, monkeypatch, kind, module, cls):
    inst = start(kind, parameters={"S0": 0.5})
    klass = getattr(_slave_module(module), cls)
    calls = []
    real_init = klass.__init__

    def counting_init(self, **kwargs):
        calls.append("__init__")
        real_init(self, **kwargs)

    monkeypatch.setattr(klass, "__init__", counting_init)
    monkeypatch.setattr(klass, "reset", lambda self: calls.append("reset"), raising=True)
    assert inst.fmu.reset() == OK
    assert calls == ["__init__"]
    assert inst.fmu.getReal([inst.vr("S0")]) == [0.2]  # the start value


@pytest.mark.parametrize("kind", ["tt", "vd"])
def test_reset_after_a_run_gives_the_results_of_a_fresh_instance(start, kind):
    h = 0.1 if kind == "tt" else 0.01
    parameters = {"S0": 0.4, "W": 2e5} if kind == "tt" else {"S0": 0.4, "W": 2e5, "u0": 0.3}
    inputs = {"v_left": 0.8, "v_right": 1.1} if kind == "tt" else dict(VD_DRIVE, thrust_right=2500.0)
    inst = start(kind, parameters, inputs)
    for k in range(20):
        assert step(inst, k * h, h) == OK
    inst.set({"W" if kind == "tt" else "thrust_left": NAN})
    assert step(inst, 20 * h, h) == DISCARD
    assert inst.fmu.reset() == OK
    initialise(inst, parameters, inputs)
    fresh = start(kind, parameters, inputs)
    assert outputs(inst) == outputs(fresh)  # at t = 0
    for k in range(20):
        assert step(inst, k * h, h) == step(fresh, k * h, h) == OK
        assert outputs(inst) == outputs(fresh)


@pytest.mark.parametrize("source, cls", [("terraintrack_slave.py", "TerrainTrack"),
                                         ("vehicledynamics_slave.py", "VehicleDynamics")])
def test_python_reset_method_restores_a_fresh_instance(source, cls):
    # not called by pythonfmu 0.7.0 (see above); a host that calls it gets a new instance's values
    spec = importlib.util.spec_from_file_location(f"_robustness_{cls}", ROOT / "fmu_src" / source)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    slave = getattr(module, cls)(instance_name="used")
    slave.S0, slave.W, slave.max_step = 0.5, 1e5, 10.0
    slave.exit_initialization_mode()
    assert slave.do_step(0.0, 0.01)
    slave.reset()
    fresh = getattr(module, cls)(instance_name="fresh")
    assert slave._get_fmu_state() == fresh._get_fmu_state()


# --- 4 (quick check; 1000 cycles in test_long_runs.py): instantiation leaks no class ----------------------------

@pytest.mark.parametrize("kind, module, cls", [("tt", "terraintrack_slave", "TerrainTrack"),
                                               ("vd", "vehicledynamics_slave", "VehicleDynamics")])
def test_instantiation_leaks_no_class_and_keeps_the_module_alive(start, kind, module, cls):
    # pythonfmu 0.7.0 executes the slave file again at every fmi2Instantiate, keeps every class it finds
    # there and releases a reference to the module's dict it never took; the block at the end of each
    # slave file makes up for both (docs/robustness.md)
    import gc

    start(kind)
    namespace = _slave_module(module).__dict__
    gc.collect()
    refs, classes = sys.getrefcount(namespace), sum(type(o) is type(namespace[cls]) and o.__name__ == cls
                                                   for o in gc.get_objects())
    for _ in range(12):
        inst = start(kind)
        inst.close()
    gc.collect()
    assert sys.getrefcount(namespace) == refs
    assert sum(type(o) is type(namespace[cls]) and o.__name__ == cls for o in gc.get_objects()) == classes == 1


# --- 5: determinism -------------------------------------------------------------------------------------------

def _drive(inst, kind, k0, n, h):
    """n steps from step k0 with slowly varying inputs; the outputs after each."""
    out = []
    for k in range(k0, k0 + n):
        if kind == "tt":
            inst.set({"v_left": 0.6 + 0.01 * k, "v_right": 1.4 - 0.005 * k, "belt_left": 0.62 + 0.01 * k,
                      "belt_right": 1.41 - 0.005 * k, "w": 0.001 * k, "yaw_rate": 0.33 - 0.001 * k})
        else:
            inst.set({"thrust_right": 5000.0 + 10.0 * k, "R_left": 2000.0 - 5.0 * k, "u_lin": 0.5 + 0.001 * k})
        assert step(inst, k * h, h) == OK, inst.messages
        out.append(outputs(inst))
    return out


@pytest.mark.parametrize("kind", ["tt", "vd"])
def test_two_fresh_instances_give_bit_identical_outputs(start, kind):
    h = 0.1 if kind == "tt" else 0.01
    a, b = start(kind), start(kind)
    assert outputs(a) == outputs(b)
    assert _drive(a, kind, 0, 60, h) == _drive(b, kind, 0, 60, h)


@pytest.mark.parametrize("kind", ["tt", "vd"])
def test_get_set_fmu_state_round_trip_is_bit_identical(start, kind):
    h = 0.1 if kind == "tt" else 0.01
    inst = start(kind)
    _drive(inst, kind, 0, 20, h)
    state = inst.fmu.getFMUstate()
    first = _drive(inst, kind, 20, 15, h)
    inst.fmu.setFMUstate(state)
    inst.fmu.freeFMUstate(state)
    assert _drive(inst, kind, 20, 15, h) == first


@pytest.mark.parametrize("kind", ["tt", "vd"])
def test_serialized_fmu_state_restores_another_instance_bit_identically(start, kind):
    h = 0.1 if kind == "tt" else 0.01
    a = start(kind)
    _drive(a, kind, 0, 20, h)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUstate(state)
    first = _drive(a, kind, 20, 15, h)
    b = start(kind, parameters={"S0": 0.0})  # a different instance, overwritten by the state
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    b.fmu.freeFMUstate(restored)
    assert _drive(b, kind, 20, 15, h) == first
