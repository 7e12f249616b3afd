"""The fast paths of an FMU step give what the general code gives (issue 3 point 10, issue 4 point 8):
one-pass range checks against check_range, the FMU's own Real accessors against pythonfmu's, the
scalar inner/outer picks against numpy's, and the soil cells' leaner update against a step-by-step
reference written from the module docstring."""

import math
import sys

import numpy as np
import pytest
from pythonfmu import Fmi2Slave

from turntrac import CONSISTENT, SoilParameters
from turntrac.parameters import COUPLING_RANGES, SOIL_RANGES, VEHICLE_RANGES, check_vehicle
from turntrac.soil_cells import AGE, SHEAR, ZK, SoilCells, fresh_fields
from turntrac.sinkage import contact_time, ground_pressure, kelvin_time
from turntrac.steady import turning_forces
from turntrac.validation import InputRangeError, RangeTable, check_range, check_ranges, range_table

# every kind of bound: closed, open, infinite (the vehicle inputs, the soil and coupling parameters)
ROWS = range_table(VEHICLE_RANGES) + range_table(SOIL_RANGES) + range_table(COUPLING_RANGES)


def _message(fn):
    try:
        fn()
    except InputRangeError as err:
        return str(err)
    return None


def _probes(lo, hi, lo_open, hi_open):
    """Values at, inside and outside the bounds of one row, and the non-finite ones."""
    out = [math.nan, math.inf, -math.inf, 0.0, 1.0, -1.0]
    for b in (lo, hi):
        if math.isfinite(b):
            out += [b, math.nextafter(b, -math.inf), math.nextafter(b, math.inf)]
    return out


@pytest.mark.parametrize("row", ROWS, ids=[r[0] for r in ROWS])
def test_check_ranges_accepts_and_refuses_exactly_what_check_range_does(row):
    name, lo, hi, lo_open, hi_open, unit = row
    for x in _probes(lo, hi, lo_open, hi_open):
        expected = _message(lambda: check_range(name, x, lo, hi, lo_open, hi_open, unit))
        got = _message(lambda: check_ranges(RangeTable([row]), (x,)))
        assert got == expected, (name, x)


def test_check_vehicle_fast_path_refuses_like_the_array_path():
    good = dict(v_left=0.6, v_right=1.4, W=225e3, B=2.4, L=3.3, b=1.0, S0=0.2, mass=0.0)
    assert check_vehicle(**good) is None
    for name, bad in (("v_left", math.nan), ("W", 0.0), ("L", -1.0), ("b", math.inf), ("S0", 2.0),
                      ("S0", math.nan), ("mass", -1.0)):
        scalar = dict(good, **{name: bad})
        array = {k: np.array([v]) for k, v in scalar.items()}
        m_scalar, m_array = _message(lambda: check_vehicle(**scalar)), _message(lambda: check_vehicle(**array))
        assert m_scalar is not None and m_scalar == m_array, (name, bad)
        assert m_scalar.startswith(f"{name} = ")


@pytest.mark.parametrize("module, cls", [("terraintrack_slave", "TerrainTrack"),
                                         ("vehicledynamics_slave", "VehicleDynamics")])
def test_slave_real_accessors_match_pythonfmu(module, cls):
    sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parents[1] / "fmu_src"))
    s = getattr(__import__(module), cls)(instance_name="fast-paths")
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    reals = [vr for vr, v in s.vars.items() if type(v).__name__ == "Real"]
    ports = [vr for vr in reals if s.vars[vr].causality.name in ("input", "output")]
    parameter = next(vr for vr in reals if s.vars[vr].causality.name == "parameter")
    assert s.get_real(reals) == Fmi2Slave.get_real(s, reals)  # (a parameter among them: pythonfmu's path)
    assert s.get_real(ports) == Fmi2Slave.get_real(s, ports)  # inputs and outputs only: the fast path
    values = [float(i) + 0.5 for i in range(len(ports))]
    s.set_real(ports, values)
    assert Fmi2Slave.get_real(s, ports) == values
    start = Fmi2Slave.get_real(s, [parameter])[0]
    s.set_real([ports[0], parameter], [-1.25, start + 1.0])  # through the parameter's setter
    assert Fmi2Slave.get_real(s, [ports[0], parameter]) == [-1.25, start + 1.0]
    boolean = next((vr for vr, v in s.vars.items() if type(v).__name__ != "Real"), None)
    if boolean is not None:
        with pytest.raises(TypeError):
            s.get_real([boolean])
        with pytest.raises(TypeError):
            s.set_real([boolean], [1.0])


@pytest.mark.parametrize("speeds", [(0.6, 1.4), (1.4, 0.6), (-0.6, 0.6), (0.8, 0.8), (-1.0, -0.3)])
def test_inner_outer_picks_of_one_point_match_the_array_path(speeds):
    args = (225e3, 2.4, 3.3, 1.0, 0.2, SoilParameters(), CONSISTENT, None, 0.011, 0.012, 5e3, 6e3, 0.011, 0.012,
            5.0, 2.0)
    one = turning_forces(*speeds, *args)  # plain floats: the scalar path of an FMU step
    many = turning_forces(np.array([speeds[0]]), np.array([speeds[1]]), *args)
    assert type(one.left_inner) is bool
    for name in ("F_i", "F_o", "Z_i", "Z_o", "R_i", "R_o", "F_T_i", "F_T_o"):
        assert getattr(one, name) == pytest.approx(float(np.ravel(getattr(many, name))[0]), rel=1e-15), name
    # the inner crawler is the slower one (|v| = |omega| x distance from the turn centre), or the left one
    # when both are equally fast (SPEC 2); its picks are its own fields
    inner = "left" if abs(speeds[0]) <= abs(speeds[1]) else "right"
    outer = "right" if inner == "left" else "left"
    for name in ("F", "Z", "R", "F_T"):
        assert getattr(one, f"{name}_i") == getattr(one, f"{name}_{inner}")
        assert getattr(one, f"{name}_o") == getattr(one, f"{name}_{outer}")


@pytest.mark.parametrize("bound", [np.inf, 3600.0, 2.0])
def test_contact_time_of_two_floats_matches_the_array_path(bound):
    speeds = [1.1, -1.1, 0.0, -0.0, 1e-300, 5e-324, 3.3, -1e300]
    one = [contact_time(3.3, v, bound) for v in speeds]  # floats: the fast path of an FMU step
    with np.errstate(over="ignore"):  # (3.3/5e-324 overflows to inf, as the float division does)
        many = contact_time(3.3, np.array(speeds), bound)
    assert all(type(t) is float for t in one)
    np.testing.assert_array_equal(one, many)
    assert one[0] == pytest.approx(min(3.0, bound), rel=1e-15)  # L/|v| = 3.3/1.1 s (hand computation)


def _reference_advance(cells, dt, u, sigma, soil, reading):
    """The update of the soil_cells docstring, one cell at a time (a slow, independent reading)."""
    T = kelvin_time(soil, reading)
    f = cells.f
    n, dxi = cells.n, cells.dxi
    zk_eq = sigma / soil.E2_tilde
    for c in (0, 1):
        for j in range(n + 1):
            # zk_eq + (zk - zk_eq) e^(-dt/T), written as zk e^(-dt/T) + zk_eq (1 - e^(-dt/T)): the first
            # form loses about 5e-11 relative to cancellation in the young cells near the leading end,
            # where zk << zk_eq (against 50-digit decimal arithmetic: 5e-11 and 1e-16)
            f[ZK, c, j] = f[ZK, c, j] * math.exp(-dt / T) + zk_eq * -math.expm1(-dt / T)
            f[AGE, c, j] += dt
    for c in (0, 1):
        if u[c] == 0.0:
            continue
        speed = abs(u[c])
        assert (u[c] > 0) == (cells.lead[c] > 0)  # no reversal in this reference
        for j in range(1, n + 1):
            f[SHEAR, c, j] += speed * dt
        f[:, c, 0] = 0.0
        moved = cells.psi[c] + speed * dt
        k = math.floor(moved / dxi)
        cells.psi[c] = max(moved - k * dxi, 0.0)
        for j in range(n, 0, -1):  # cell j-1 (column j) takes the cell k places nearer the leading end
            src = j - k
            if src >= 1:
                f[:, c, j] = f[:, c, src]
            else:
                f[:, c, j] = fresh_fields((cells.psi[c] + (j - 1) * dxi) / speed, speed, sigma, soil, T)


@pytest.mark.parametrize("h", [0.01, 0.05, 0.3])
def test_soil_cell_update_matches_a_cell_by_cell_reference(h):
    soil, sigma = SoilParameters(), ground_pressure(225e3, 1.0, 3.3)
    fast = SoilCells.steady(40, 3.3, (0.6, 1.4), sigma, soil, CONSISTENT)
    ref = fast.copy()
    for k in range(60):
        u = (0.6 * (1 + 0.1 * math.sin(k)), 1.4, )
        fast.advance(h, u, sigma, soil, CONSISTENT)
        _reference_advance(ref, h, u, sigma, soil, CONSISTENT)
    np.testing.assert_allclose(fast.f[:, :, :-1], ref.f[:, :, :-1], rtol=1e-13, atol=1e-18)
    np.testing.assert_array_equal(fast.psi, ref.psi)
