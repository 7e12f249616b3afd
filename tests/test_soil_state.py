"""The soil-cell state of SPEC §10 (issue 3): convergence and the default cell count, independence of the
communication step, the start state, exact reduction to the steady formulas, creep at standstill and
under a load step against Eq (1) in closed form, ruts, reversal and spin, and FMU state round trips."""

import json
import math

import numpy as np
import pytest
from scipy import integrate

from turntrac import AS_PRINTED, CONSISTENT, SoilParameters, steady_turn
from turntrac.resistance import motion_resistance_local_sinkage
from turntrac.sinkage import creep_compliance, ground_pressure
from turntrac.soil_cells import AGE, N_CELLS, SHEAR, ZK, SoilCells
from turntrac.terrain import TerrainModel

SOIL = SoilParameters()
GEOM = dict(W=225e3, B=2.4, L=3.3, b=1.0)
P = ground_pressure(225e3, 1.0, 3.3)  # base-case ground pressure [Pa]
OUT = ("F_left", "F_right", "Z_left", "Z_right", "R_left", "R_right", "rut_left", "rut_right", "s0", "M_r")


def model(reading=CONSISTENT, **kw):
    return TerrainModel(SOIL, reading, 0.2, **kw)


def run(m, history, h):
    """Drive a model through a piecewise-constant history [(duration, v_left, v_right, W)] at step h;
    return {time: outputs} at every whole second."""
    out = {}
    t_end = 0.0
    k_total = 0
    for duration, vl, vr, W in history:
        n = round(duration / h)
        for _ in range(n):
            res = m.step(h, vl, vr, W, 2.4, 3.3, 1.0)
            k_total += 1
            t = round(k_total * h, 9)
            if abs(t - round(t)) < 1e-9:
                out[round(t)] = res
        t_end += duration
    return out


def rel(a, b):
    return abs(a - b) / max(abs(b), 1e-12)


# --- 1. convergence study: the default cell count -----------------------------------------------------

SPEEDS = [0.005, 0.05, 0.3, 0.6, 1.0, 1.4, 3.0]  # crawler speeds of the steady profiles studied [m/s]
#: turns of the exact-reduction test (section 4): (v_left, v_right) [m/s]
TURNS = [(0.6, 1.4), (1.0, 1.0), (-0.5, 1.5), (0.05, 1.0), (-0.6, -1.4), (-1.0, 1.0), (0.3, 0.31)]
REDUCTION_STEPS = (40, 0.73)  # steps of [s] at constant inputs: the grid moves through every offset ψ


def _steady_errors(n):
    """Largest relative error of the cell outputs against the steady closed forms, over SPEEDS (the cells
    as they start, ψ = 0), and of every output of OUT after REDUCTION_STEPS at constant inputs over TURNS
    and both readings (the criterion of issue 3, point 4)."""
    worst = 0.0
    for u in SPEEDS:
        cells = SoilCells.steady(n, 3.3, (u, -u), P, SOIL, CONSISTENT)
        Z, mean, rut, R = cells.outputs((u, -u), P, 1.0, SOIL, CONSISTENT)
        exact_R = motion_resistance_local_sinkage(1.0, 3.3, u, P, SOIL)
        exact = steady_turn(u, u)  # mean sinkage and rut of a crawler at speed u
        worst = max(worst, rel(R[0], exact_R), rel(R[1], exact_R), rel(Z[0], float(exact.Z_left)),
                    rel(rut[1], float(exact.rut_left)))
    k, h = REDUCTION_STEPS
    for reading in (CONSISTENT, AS_PRINTED):
        for speeds in TURNS:
            m = model(reading, n_cells=n)
            m.start(*speeds, 225e3, 2.4, 3.3, 1.0)
            for _ in range(k):
                res = m.step(h, *speeds, 225e3, 2.4, 3.3, 1.0)
            ref = steady_turn(*speeds, reading=reading)
            for name in OUT:  # relative, beyond an absolute 1e-9 (outputs that are 0)
                expected = float(getattr(ref, name))
                excess = abs(getattr(res, name) - expected) - 1e-9
                worst = max(worst, excess / abs(expected) if excess > 0.0 else 0.0)
    return worst


def test_convergence_study_sets_the_default_cell_count():
    # the error falls like N^-3 from N = 100 on (the power-law rule with its curvature correction, and the
    # trailing end extrapolated over at most one cell; without the correction it fell like N^-2), and
    # N_CELLS is the smallest count of the study's doubling ladder whose error is below 1e-4 (issue 3:
    # exact reduction at 1e-4)
    ladder = [25, 50, 100, 200, 400]
    errors = {n: _steady_errors(n) for n in ladder}
    for a, b in zip(ladder[2:], ladder[3:]):  # from N = 100 on (coarser grids do not resolve the
        assert errors[a] / errors[b] > 6.0, errors  # slowest crawler's rise to the cap); N^-3 gives 8
    meets = [n for n in ladder if errors[n] < 1e-4]
    assert meets[0] == N_CELLS, errors
    assert all(errors[n] < 1e-4 for n in ladder if n >= N_CELLS)


def test_a_crawler_starting_with_its_first_cell_at_the_leading_end_uses_the_power_law_there():
    # ψ = 0 (the steady start): the interval from the leading end to the second cell starts at d = 0, so
    # the power law through the origin takes the next interval's exponent. With the trapezoid rule there
    # (the rule before this test), a slow crawler's resistance was 1.5e-4 off at N = 100, 1.2e-4 of it in
    # that interval (against scipy quad of the steady profile, interval by interval); now 2.4e-5. The
    # reference is the closed form of Eq (8) with local sinkage, which test_equations.py checks against
    # quad (test_local_sinkage_resistance_equals_quadrature)
    u = 0.005
    cells = SoilCells.steady(100, 3.3, (u, u), P, SOIL, CONSISTENT)
    assert np.all(cells.psi == 0.0)
    R = cells.outputs((u, u), P, 1.0, SOIL, CONSISTENT)[3]
    assert rel(R[0], motion_resistance_local_sinkage(1.0, 3.3, u, P, SOIL)) < 5e-5


# --- 2. independence of the communication step --------------------------------------------------------

HISTORY = [  # (duration [s], v_left, v_right, W): straight, turn, stop, reverse, spin, load change
    (5.0, 0.8, 0.8, 225e3), (6.0, 0.6, 1.4, 225e3), (4.0, 0.0, 0.0, 225e3), (5.0, -0.5, -0.7, 225e3),
    (4.0, -0.6, 0.6, 225e3), (6.0, 0.3, 0.9, 260e3), (5.0, 1.2, 1.0, 200e3),
]


@pytest.mark.parametrize("reading", [CONSISTENT, AS_PRINTED], ids=lambda r: r.name)
def test_outputs_do_not_depend_on_the_communication_step(reading):
    runs = {}
    for h in (0.01, 0.1, 1.0):
        m = model(reading)
        m.start(0.8, 0.8, 225e3, 2.4, 3.3, 1.0)
        runs[h] = run(m, HISTORY, h)
    times = sorted(runs[1.0])
    assert len(times) == 35
    for t in times:
        for h in (0.01, 0.1):
            for name in OUT:
                a, b = getattr(runs[h][t], name), getattr(runs[1.0][t], name)
                assert abs(a - b) <= 1e-3 * max(abs(b), 1e-9) + 1e-9, (t, h, name, a, b)


# --- 3. the start state ---------------------------------------------------------------------------------

@pytest.mark.parametrize("reading", [CONSISTENT, AS_PRINTED], ids=lambda r: r.name)
@pytest.mark.parametrize("speeds", [(0.6, 1.4), (1.0, 1.0), (-0.5, 1.5), (-0.7, -1.3), (-1.0, 1.0), (0.0, 0.0)])
def test_outputs_at_start_equal_the_steady_formulas(reading, speeds):
    res = model(reading).start(*speeds, 225e3, 2.4, 3.3, 1.0)
    ref = steady_turn(*speeds, reading=reading)
    for name in OUT:
        assert rel(getattr(res, name), float(getattr(ref, name))) < 1e-4 or \
            abs(getattr(res, name) - float(getattr(ref, name))) < 1e-9, name


def test_undisturbed_start_is_the_instant_elastic_sinkage():
    # soil just loaded: z = σ/Ẽ1 everywhere (Eq 1 at t = 0)
    res = model(start_undisturbed=True).start(0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
    assert res.Z_left == pytest.approx(P / 3.398e6, rel=1e-14)
    assert res.rut_right == pytest.approx(P / 3.398e6, rel=1e-14)


# --- 4. exact reduction at constant inputs ------------------------------------------------------------

@pytest.mark.parametrize("reading", [CONSISTENT, AS_PRINTED], ids=lambda r: r.name)
@pytest.mark.parametrize("speeds", TURNS)
def test_constant_inputs_stay_at_the_steady_formulas(reading, speeds):
    m = model(reading)
    m.start(*speeds, 225e3, 2.4, 3.3, 1.0)
    ref = steady_turn(*speeds, reading=reading)
    k, h = REDUCTION_STEPS
    for _ in range(k):
        res = m.step(h, *speeds, 225e3, 2.4, 3.3, 1.0)
    for name in OUT:
        expected = float(getattr(ref, name))
        assert abs(res[name] if isinstance(res, dict) else getattr(res, name) - expected) <= \
            1e-4 * abs(expected) + 1e-9, name


# --- 5. standstill, restart, reversal, spin ------------------------------------------------------------

def test_standstill_creep_follows_eq_1_for_hours():
    # undisturbed soil under a vehicle at rest: every cell follows z = σ J(t) (closed form of Eq 1)
    m = model(start_undisturbed=True)
    m.start(0.0, 0.0, 225e3, 2.4, 3.3, 1.0)
    t = 0.0
    for h in (1.0, 59.0, 540.0, 3000.0, 3600.0, 7200.0, 14400.0):
        res = m.step(h, 0.0, 0.0, 225e3, 2.4, 3.3, 1.0)
        t += h
        expected = P * float(creep_compliance(t, SOIL))
        assert res.Z_left == pytest.approx(expected, rel=1e-12)
        assert res.rut_right == pytest.approx(expected, rel=1e-12)
        assert res.F_left == 0.0 and res.F_right == 0.0  # standstill: no traction needed


def test_stop_of_two_hours_creeps_from_10_to_11_7_mm():
    # SPEC §10: mean sinkage ≈ 10.0 -> 11.7 mm after 2 h at the base load. Closed form: the cells
    # had been loaded for ξ/u when the vehicle stopped, so Z = (1/L) ∫ σ J(ξ/u + 7200 s) dξ (quad)
    u = 0.5
    m = model()
    before = m.start(u, u, 225e3, 2.4, 3.3, 1.0)
    after = m.step(7200.0, 0.0, 0.0, 225e3, 2.4, 3.3, 1.0)
    assert before.Z_left == pytest.approx(10.0e-3, abs=0.05e-3)
    expected = integrate.quad(lambda xi: P * float(creep_compliance(xi / u + 7200.0, SOIL)), 0, 3.3)[0] / 3.3
    assert after.Z_left == pytest.approx(expected, rel=1e-6)
    assert after.Z_left == pytest.approx(11.7e-3, abs=0.05e-3)


def test_restart_leaves_the_crept_soil_behind_as_a_deeper_rut():
    u = 0.5
    m = model()
    steady = m.start(u, u, 225e3, 2.4, 3.3, 1.0)
    m.step(7200.0, 0.0, 0.0, 225e3, 2.4, 3.3, 1.0)
    ruts = [m.step(0.1, u, u, 225e3, 2.4, 3.3, 1.0).rut_left for _ in range(100)]  # 10 s = 1.5 L/u
    # while the crept soil passes the trailing end (L/u = 6.6 s) the rut is its crept sinkage
    # σ J(7200 s + L/u + t) ≈ 11.7 mm; then the soil that entered after the restart: σ J(L/u) again
    assert ruts[30] == pytest.approx(P * float(creep_compliance(7200.0 + 3.3 / u + 3.1, SOIL)), rel=1e-3)
    assert ruts[30] > steady.rut_left * 1.15
    assert ruts[-1] == pytest.approx(steady.rut_left, rel=1e-9)


def test_reversal_brings_fresh_soil_in_at_the_rear():
    m = model()
    m.start(0.5, 0.5, 225e3, 2.4, 3.3, 1.0)
    m.step(3600.0, 0.0, 0.0, 225e3, 2.4, 3.3, 1.0)  # crept for an hour
    res = None
    for _ in range(50):  # 10 s backwards at 0.5 m/s: more than L/u = 6.6 s
        res = m.step(0.2, -0.5, -0.5, 225e3, 2.4, 3.3, 1.0)
    cells = m.cells
    assert np.all(cells.lead == -1.0)
    # the whole contact length is fresh soil that entered at ξ = L: age = (L - ξ)/|u|
    xi, fields = cells.positions()
    np.testing.assert_allclose(fields[AGE], (3.3 - xi) / 0.5, rtol=1e-9)
    np.testing.assert_allclose(fields[SHEAR], 3.3 - xi, rtol=1e-9)
    ref = steady_turn(-0.5, -0.5)
    assert res.F_left == pytest.approx(float(ref.F_left), rel=1e-4)
    assert res.F_left < 0  # reversing: the traction points rearward


def test_spin_turn_with_the_soil_state():
    m = model()
    m.start(0.0, 0.0, 225e3, 2.4, 3.3, 1.0)
    for _ in range(100):
        res = m.step(0.1, -0.6, 0.6, 225e3, 2.4, 3.3, 1.0)
    ref = steady_turn(-0.6, 0.6)
    for name in OUT:
        assert np.isfinite(getattr(res, name))
        assert getattr(res, name) == pytest.approx(float(getattr(ref, name)), rel=1e-4, abs=1e-9), name


# --- 6. time-varying load ----------------------------------------------------------------------------

def test_load_step_follows_the_closed_form_kelvin_response():
    # at rest: W1 for 1 h, then W2; Boltzmann superposition of Eq (1):
    # z(t) = σ1 J(t) + (σ2 - σ1) J(t - t1) for t > t1
    W1, W2, t1 = 225e3, 300e3, 3600.0
    s1, s2 = ground_pressure(W1, 1.0, 3.3), ground_pressure(W2, 1.0, 3.3)
    m = model(start_undisturbed=True)
    m.start(0.0, 0.0, W1, 2.4, 3.3, 1.0)
    m.step(t1, 0.0, 0.0, W1, 2.4, 3.3, 1.0)
    t = t1
    for h in (0.5, 100.0, 1800.0, 7200.0):
        res = m.step(h, 0.0, 0.0, W2, 2.4, 3.3, 1.0)
        t += h
        expected = s1 * float(creep_compliance(t, SOIL)) + (s2 - s1) * float(creep_compliance(t - t1, SOIL))
        assert res.Z_left == pytest.approx(expected, rel=1e-12)


# --- 7. FMU state ----------------------------------------------------------------------------------

def test_cells_serialise_exactly():
    m = model()
    m.start(0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
    m.step(1234.5, 0.0, 0.0, 225e3, 2.4, 3.3, 1.0)
    m.step(0.37, 0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
    back = SoilCells.from_dict(json.loads(json.dumps(m.cells.to_dict())))
    for name in ("f", "psi", "lead"):
        np.testing.assert_array_equal(getattr(back, name), getattr(m.cells, name))


@pytest.mark.parametrize("step", [(0.37, 0.6, 1.4, 225e3, 2.4, 3.3, 1.0),    # a shift of the cells
                                  (0.37, -0.6, 1.4, 260e3, 2.4, 3.3, 1.0),   # a reversal, a load step
                                  (0.37, 0.6, 1.4, 225e3, 2.4, 3.0, 1.0)])   # a new contact length
def test_rollback_restores_the_cells_exactly_and_the_next_step_is_as_if_none_was_taken(step):
    # what a refused FMU step relies on (the FMU calls checkpoint before and rollback after a refusal)
    m, twin = model(), model()
    for x in (m, twin):
        x.start(0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
        x.step(0.21, 0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
    before = {name: np.copy(getattr(m.cells, name)) for name in ("f", "psi", "lead")}
    m.checkpoint()
    m.step(*step)
    m.rollback()
    for name, value in before.items():
        np.testing.assert_array_equal(getattr(m.cells, name), value)
    assert m.cells.L == 3.3
    a, b = m.step(0.5, 0.7, 1.2, 225e3, 2.4, 3.3, 1.0), twin.step(0.5, 0.7, 1.2, 225e3, 2.4, 3.3, 1.0)
    for name in OUT:
        assert getattr(a, name) == getattr(b, name), name


def test_random_histories_are_accepted_with_finite_outputs_within_their_ranges():
    # speeds with stops, reversals and spins, load and contact-length changes, steps of 10 ms to 5 min,
    # coarse and fine grids, both readings, both starts (fixed seed). Found by this test, in the code
    # before it: the cap crossing divided by zero and overflowed (a float power) at small cell counts
    # after an undisturbed start, and as printed the Eq (7) number went negative at the trailing end
    # after a reversal (its extrapolation from a profile falling steeply towards the trailing end)
    rng = np.random.default_rng(7)
    for case in range(40):
        n = int(rng.choice([2, 3, 5, 17, 50]))
        reading = AS_PRINTED if rng.random() < 0.4 else CONSISTENT
        m = model(reading, n_cells=n, start_undisturbed=bool(rng.random() < 0.4))
        m.start(0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
        for k in range(60):
            vl = 0.0 if rng.random() < 0.2 else float(rng.uniform(-1.5, 1.5))
            vr = float(rng.uniform(-1.5, 1.5))
            W = float(rng.uniform(1.5e5, 3e5))
            L = 3.3 if rng.random() < 0.8 else float(rng.uniform(2.5, 4.0))
            h = float(rng.choice([0.01, 0.1, 1.0, 10.0, 300.0]))
            res = m.step(h, vl, vr, W, 2.4, L, 1.0)
            where = (case, k, n, reading.name)
            for name in OUT:
                assert math.isfinite(getattr(res, name)), (where, name)
            for name in ("Z_left", "Z_right", "R_left", "R_right", "rut_left", "rut_right"):
                assert getattr(res, name) >= 0.0, (where, name, getattr(res, name))


def _drive(slave, t0, n, h=0.1):
    out = []
    for k in range(n):
        slave.set(v_left=0.6 + 0.01 * k, v_right=1.4 - 0.005 * k)
        slave.fmu.doStep(currentCommunicationPoint=t0 + k * h, communicationStepSize=h)
        out.append([slave.get(name) for name in OUT])
    return out


def test_fmu_declares_state_capabilities(fmu_path):
    from fmpy import read_model_description

    cs = read_model_description(str(fmu_path)).coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def test_fmu_get_set_state_round_trip_restores_the_cells(slave_factory):
    slave = slave_factory()
    _drive(slave, 0.0, 20)
    state = slave.fmu.getFMUState()
    first = _drive(slave, 2.0, 15)
    slave.fmu.setFMUState(state)
    again = _drive(slave, 2.0, 15)
    slave.fmu.freeFMUState(state)
    assert again == first  # bit-identical


def test_fmu_serialized_state_restores_another_instance(slave_factory):
    a = slave_factory()
    _drive(a, 0.0, 20)
    state = a.fmu.getFMUState()
    blob = a.fmu.serializeFMUstate(state)
    a.fmu.freeFMUState(state)
    first = _drive(a, 2.0, 15)
    b = slave_factory()
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUState(restored)
    b.fmu.freeFMUState(restored)
    assert _drive(b, 2.0, 15) == first


def test_fmu_soil_state_follows_the_package(slave_factory):
    # the wrapper adds no physics: the FMU equals TerrainModel step for step
    slave = slave_factory()
    m = model()
    m.start(0.6, 1.4, 225e3, 2.4, 3.3, 1.0)
    for k in range(30):
        vl, vr = (0.0, 0.0) if 10 <= k < 20 else (0.6, 1.4)
        slave.set(v_left=vl, v_right=vr)
        slave.fmu.doStep(currentCommunicationPoint=k * 50.0, communicationStepSize=50.0)
        res = m.step(50.0, vl, vr, 225e3, 2.4, 3.3, 1.0)
        for name in OUT:
            assert slave.get(name) == pytest.approx(getattr(res, name), rel=1e-14, abs=1e-300), (k, name)
