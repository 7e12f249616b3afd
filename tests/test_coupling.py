"""Issue 4: VehicleDynamics FMU, the coupling as data, the master, and the cross-check of SPEC §11.

In steady state, with sgn -> sign, the coupled vehicle's equations are rows 1-3 of Eq (11) in the
consistent reading, so the pair driven by the belt speeds of a target turn must settle at thrusts equal
to TerrainTrack's steady tractions F_left, F_right (at the kinematics reached)."""

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest

from harness.coupling import CONNECTIONS, TERRAIN, VEHICLE
from harness.master import CoSimulation, CoSimulationError, Connection, Instance, check_connections
from harness.scenarios import Setup, belts_for_turn, run, turn
from turntrac import SoilParameters, steady_turn
from turntrac.coupling import sat_integrals, thrust_janosi
from turntrac.resistance import shear_strength

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def fmus(fmu_path, vd_path):
    """Both FMUs, fresh."""
    return fmu_path, vd_path


def setup(fmus, **kw):
    return Setup(terrain_fmu=fmus[0], vehicle_fmu=fmus[1], **kw)


# --- the FMU and the connections -----------------------------------------------------------------------

def test_vehicle_dynamics_fmu_validates_with_units(fmus):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[1])) == []
    md = read_model_description(str(fmus[1]))
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit, v.name
    names = {v.name for v in md.modelVariables}
    assert {"u", "w", "omega", "X", "Y", "psi", "v_left", "v_right", "I_G", "mass", "S0"} <= names


def test_connections_fit_both_model_descriptions(fmus):
    instances = {TERRAIN: Instance(TERRAIN, fmus[0]), VEHICLE: Instance(VEHICLE, fmus[1])}
    try:
        assert check_connections(instances, CONNECTIONS) == []
        wrong = [Connection(TERRAIN, "thrust_left", VEHICLE, "thrust_left", "kN"),   # unit
                 Connection(VEHICLE, "R_left", TERRAIN, "w", "N"),           # causality: R_left is a VD input
                 Connection(TERRAIN, "nope", VEHICLE, "R_right", "N")]       # name
        problems = check_connections(instances, wrong)
        assert len(problems) >= 3
        assert any("unit 'N'" in p and "'kN'" in p for p in problems)
        assert any("causality 'input'" in p for p in problems)
        assert any("no variable 'nope'" in p for p in problems)
    finally:
        for inst in instances.values():
            inst.close()


def test_bad_connection_stops_before_the_first_step(fmus):
    bad = CONNECTIONS + (Connection(VEHICLE, "u", TERRAIN, "W", "m/s"),)  # W is in N
    sim = CoSimulation({TERRAIN: fmus[0], VEHICLE: fmus[1]}, bad, {}, 0.01, [(VEHICLE, "u")])
    with pytest.raises(CoSimulationError, match="unit 'N'"):
        sim.run(0.1)


def test_a_refused_input_stops_the_run_with_the_fmu_message(fmus):
    s = setup(fmus, terrain_parameters={"W": -1.0})
    with pytest.raises(CoSimulationError, match=r"terrain: doStep at t = 0 s returned discard: W = -1\.0 N"):
        turn(s, radius=3.0, speed=1.0, duration=0.1)


def test_time_comes_from_the_step_counter_and_extraction_folders_are_removed(fmus, tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    res = turn(setup(fmus, step=0.1), radius=3.0, speed=1.0, duration=3.0)
    np.testing.assert_array_equal(res["time"], np.arange(31) * 0.1)  # t = k h, not a running sum
    assert list(tmp_path.iterdir()) == []


# --- the ground-force laws -------------------------------------------------------------------------

@pytest.mark.parametrize("w, omega", [(0.05, 0.3), (-0.2, 0.3), (0.0, 0.0), (0.4, 0.1), (1e-4, 1e-6), (0.3, -0.2)])
def test_sat_integrals_against_quadrature(w, omega):
    from scipy import integrate

    L, eps = 3.3, 1e-2
    g = lambda y: max(-1.0, min(1.0, (w - omega * y) / eps))
    pts = [y for y in ((w - eps) / omega, (w + eps) / omega) if -L / 2 < y < L / 2] if omega else []
    i0 = integrate.quad(g, -L / 2, L / 2, points=pts or None, epsabs=1e-13)[0]
    i1 = integrate.quad(lambda y: y * g(y), -L / 2, L / 2, points=pts or None, epsabs=1e-13)[0]
    got = sat_integrals(w, omega, L, eps)
    assert got[0] == pytest.approx(i0, abs=1e-10)
    assert got[1] == pytest.approx(i1, abs=1e-10)
    # the derivatives against central differences of the integrals themselves
    h = 1e-7
    for k, (dw, dom) in enumerate(((h, 0.0), (0.0, h))):
        up, down = sat_integrals(w + dw, omega + dom, L, eps), sat_integrals(w - dw, omega - dom, L, eps)
        assert got[2][k] == pytest.approx((up[0] - down[0]) / (2 * h), rel=1e-5, abs=1e-6)
        assert got[3][k] == pytest.approx((up[1] - down[1]) / (2 * h), rel=1e-5, abs=1e-6)


@pytest.mark.parametrize("law", ["ideal", "janosi"])
@pytest.mark.parametrize("v", [(1.0, 0.05, 0.33), (0.3, -0.01, 0.1), (0.0, 0.0, 0.5), (-0.4, 0.02, -0.2)])
def test_ground_force_jacobian_against_differences(law, v):
    from turntrac.coupling import ground_forces, thrust_ideal

    def thrust(b):
        return (lambda u: thrust_ideal(b, u, 1e6)) if law == "ideal" else \
            (lambda u: thrust_janosi(b, u, 23838.0, 3.3, 0.02, 0.01))

    args = (thrust(0.6), thrust(1.4), 2.4, 3.3, 12900.0, 12950.0, 9700.0, 4500.0, 1e-2, 1e-2)
    _, F, J = ground_forces(*v, *args)
    h = 1e-7
    tol = 1e-8 * max(abs(x) for row in J for x in row)  # round-off of the differences of large forces
    for j in range(3):
        up, down = list(v), list(v)
        up[j] += h
        down[j] -= h
        Fu, Fd = ground_forces(*up, *args)[1], ground_forces(*down, *args)[1]
        for i in range(3):
            assert J[i][j] == pytest.approx((Fu[i] - Fd[i]) / (2 * h), rel=1e-5, abs=tol), (i, j)


def test_janosi_law_limits():
    # Janosi-Hanamoto: no slip no thrust; full slip -> T_max (1 - K/L); sign follows the slip
    T_max, L, K = 23838.0, 3.3, 0.02
    assert thrust_janosi(1.0, 1.0, T_max, L, K, 0.01) == 0.0
    assert thrust_janosi(1.0, 0.0, T_max, L, K, 0.01) == pytest.approx(T_max * (1 - K / L * (1 - math.exp(-L / K))))
    assert thrust_janosi(0.0, 1.0, T_max, L, K, 0.01) == pytest.approx(-T_max * (1 - K / L * (1 - math.exp(-L / K))))
    # small slip i: T ≈ T_max i L/(2K) (first term of the series)
    i = 1e-5
    assert thrust_janosi(1.0, 1.0 - i, T_max, L, K, 0.01) == pytest.approx(T_max * i * L / (2 * K), rel=1e-3)


# --- the cross-check of SPEC §11 ---------------------------------------------------------------------

def _settled(res):
    last = res[-1]
    return last, res[-200:]


@pytest.mark.parametrize("radius", [0.8, 1.5, 3.0, 10.0])
def test_ideal_law_settles_at_the_steady_tractions(fmus, radius):
    res = turn(setup(fmus), radius=radius, speed=1.0, duration=20.0)
    last, tail = _settled(res)
    # settled: the thrusts no longer change, beyond a ripple two orders below the cross-check's 1e-3 (the
    # outputs at constant inputs move with the grid's offset ψ, by about 1e-6 at the default 100 cells)
    assert np.ptp(tail["thrust_right"]) < 1e-5 * abs(last["thrust_right"])
    for side in ("left", "right"):
        assert last[f"thrust_{side}"] == pytest.approx(last[f"F_{side}"], rel=1e-3), side
    # and those are the steady formulas (package, closed form) at the kinematics reached
    ref = steady_turn(float(last["v_left"]), float(last["v_right"]))
    assert last["thrust_left"] == pytest.approx(float(ref.F_left), rel=1e-3)
    assert last["thrust_right"] == pytest.approx(float(ref.F_right), rel=1e-3)
    # the ideal law follows the commanded kinematics
    bl, br = belts_for_turn(1.0, radius, 2.4)
    assert last["v_left"] == pytest.approx(bl, abs=1e-3) and last["v_right"] == pytest.approx(br, abs=1e-3)
    # the pole: s0 = w/ω
    assert last["w"] / last["omega"] == pytest.approx(last["s0"], rel=1e-3)


def test_janosi_law_settles_at_the_steady_tractions_where_the_sediment_carries_the_turn(fmus):
    # a wide, short, light vehicle in a slow, gentle turn: F_left, F_right below F_available (test_steady)
    # ω = 0.03 rad/s is slow: the regularised Coulomb law departs from sign() by ~(eps_slide/(ω L))², so
    # the sliding regularisation is narrowed to 1e-4 m/s to approach "sgn -> sign" of SPEC §11
    geometry = dict(B=4.0, L=2.0, W=100e3)
    res = turn(setup(fmus, thrust_law=2, eps_slide=1e-4, **geometry), radius=10.0, speed=0.3, duration=40.0)
    last, tail = _settled(res)
    assert abs(last["F_right"]) < last["F_available"] and abs(last["F_left"]) < last["F_available"]
    assert np.ptp(tail["thrust_right"]) < 1e-5 * abs(last["thrust_right"])
    for side in ("left", "right"):
        assert last[f"thrust_{side}"] == pytest.approx(last[f"F_{side}"], rel=1e-3), side


def test_janosi_base_case_slips_and_understeers(fmus):
    # SPEC §8: at r' = 3 m, v = 1 m/s the outer crawler needs ≈ 33 kN, the simulant gives ≈ 24 kN
    res = turn(setup(fmus, thrust_law=2), radius=3.0, speed=1.0, duration=20.0)
    last = res[-1]
    commanded = (last["belt_right"] - last["belt_left"]) / 2.4  # 1/3 rad/s
    assert abs(last["omega"]) < 0.5 * commanded                 # under-steers
    assert abs(last["thrust_right"]) <= last["F_available"]      # thrust limited by the sediment
    assert last["belt_right"] - last["v_right"] > 0.1            # the outer crawler slips


# --- step size: stability and convergence ------------------------------------------------------------

def test_base_case_turn_is_stable_at_10_ms_and_converges_as_the_step_shrinks(fmus):
    final = {}
    for h in (0.04, 0.02, 0.01, 0.005):
        res = turn(setup(fmus, step=h), radius=3.0, speed=1.0, duration=20.0)
        assert np.all(np.isfinite(res["X"])) and np.all(np.isfinite(res["thrust_right"]))
        # stable: after the start-up the thrust stays within 5 % of its settled value
        settled = res["thrust_right"][-1]
        assert np.all(np.abs(res["thrust_right"][len(res) // 4:] - settled) < 0.05 * abs(settled)), h
        final[h] = res[-1]
    ref = final[0.005]
    err = {h: math.hypot(final[h]["X"] - ref["X"], final[h]["Y"] - ref["Y"]) for h in (0.04, 0.02, 0.01)}
    # first-order convergence: each halving at least divides the position error by 1.5
    assert err[0.04] > 1.5 * err[0.02] > 2.25 * err[0.01]
    assert err[0.01] < 1e-3  # [m] after 20 s and 6.7 m of path


def test_no_lateral_chatter_after_a_turn(fmus):
    # the lateral Coulomb law changes by F_T·2L·(1/ε) over ε = 1e-3 m/s: a step of 10 ms that took it
    # as its linearisation at the start of the step would jump across the kink every step (a chatter
    # of some 0.04 m/s). The vehicle evaluates the law inside its backward Euler step instead, so after
    # the turn w and ω come to rest at zero (to round-off) and the vehicle drives straight.
    def schedule(t):
        return belts_for_turn(1.0, 3.0, 2.4) if t < 5.0 else (1.0, 1.0)

    res = run(setup(fmus), schedule, 10.0)
    tail = res[-100:]
    assert np.max(np.abs(tail["w"])) < 1e-9 and np.max(np.abs(tail["omega"])) < 1e-9
    assert np.ptp(tail["psi"]) < 1e-9  # heading constant: no sideways drift of the path
