"""The master's per-step calls (harness/master.py: prepared value-reference arrays and buffers on the C
functions) against a plain master on fmpy's FMU2Slave calls, one value at a time: the same numbers, bit
for bit, for both algorithms, any layout of the connections and of the driver's commands; a failed call
stops the run with the FMU instance, the call and the time."""

import tempfile

import numpy as np
import pytest

from harness import master
from harness.coupling import CONNECTIONS, TERRAIN, VEHICLE
from harness.master import CoSimulation, CoSimulationError, Connection, Instance
from harness.scenarios import RECORD, Setup, belts_for_turn

H = 0.01
VEHICLE2 = "vehicle2"


def start_values(setup=Setup(), radius=3.0, speed=1.0):
    """The start values of ``scenarios.run`` for a turn."""
    bl, br = belts_for_turn(speed, radius, setup.B)
    laws = dict(eps_slide=setup.eps_slide, eps_speed=setup.eps_speed)
    terrain = dict(W=setup.W, B=setup.B, L=setup.L, b=setup.b, S0=setup.S0, thrust_law=1, as_printed=False,
                   v_left=bl, v_right=br, belt_left=bl, belt_right=br, w=0.0, yaw_rate=(br - bl) / setup.B, **laws)
    vehicle = dict(W=setup.W, B=setup.B, L=setup.L, S0=setup.S0, u0=0.5 * (bl + br), omega0=(br - bl) / setup.B,
                   **laws)
    return {TERRAIN: terrain, VEHICLE: vehicle}, (bl, br)


def plain_master(fmus, connections, parameters, record, n_steps, algorithm, driver):
    """The co-simulation of CoSimulation.run with one getReal/setReal per value through FMU2Slave."""
    insts = {name: Instance(name, path) for name, path in fmus.items()}
    try:
        for inst in insts.values():
            inst.instantiate()
            inst.fmu.setupExperiment(startTime=0.0)
            inst.set(parameters.get(inst.name, {}))
            inst.fmu.enterInitializationMode()

        def exchange(name):
            for c in connections:
                if c.source == name:
                    value = insts[name].fmu.getReal([insts[name].vr(c.output)])
                    insts[c.target].fmu.setReal([insts[c.target].vr(c.input)], value)

        def drive(t):
            for (name, var), value in driver(t).items():
                insts[name].set({var: value})

        def row(t):
            return [t] + [insts[i].fmu.getReal([insts[i].vr(v)])[0] for i, v in record]

        for name in insts:
            insts[name].fmu.exitInitializationMode()
            if algorithm == "gauss-seidel":
                exchange(name)
        if algorithm == "jacobi":
            for name in insts:
                exchange(name)
        drive(0.0)
        rows = [row(0.0)]
        for k in range(n_steps):
            t = k * H
            drive(t)
            for name in insts:
                insts[name].fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
                if algorithm == "gauss-seidel":
                    exchange(name)
            if algorithm == "jacobi":
                for name in insts:
                    exchange(name)
            rows.append(row((k + 1) * H))
    finally:
        for inst in insts.values():
            inst.close()
    return np.array(rows)


def as_array(result):
    return np.column_stack([result[n] for n in result.dtype.names])


def belt_driver(bl, br):
    """Belt speeds of the turn, slower from step 10 on; other key sets now and then (cached plans):
    commands to two instances, interleaved, and an Integer (thrust_law, unchanged: the general path)."""
    def driver(t):
        k = round(t / H)
        scale = 1.0 if k < 10 else 0.9
        if k % 7 == 3:
            return {(TERRAIN, "belt_right"): br * scale, (VEHICLE, "R_left"): 0.0,
                    (TERRAIN, "belt_left"): bl * scale}
        if k % 7 == 5:
            return {(TERRAIN, "belt_left"): bl * scale, (TERRAIN, "thrust_law"): 1,
                    (TERRAIN, "belt_right"): br * scale}
        if k % 7 == 6:
            return {}
        return {(TERRAIN, "belt_left"): bl * scale, (TERRAIN, "belt_right"): np.float64(br * scale)}
    return driver


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_same_numbers_as_plain_fmpy_calls(fmu_path, vd_path, algorithm):
    parameters, (bl, br) = start_values()
    fmus = {TERRAIN: fmu_path, VEHICLE: vd_path}
    driver = belt_driver(bl, br)
    got = CoSimulation(fmus, CONNECTIONS, parameters, H, RECORD, algorithm=algorithm).run(30 * H, driver=driver)
    expected = plain_master(fmus, CONNECTIONS, parameters, RECORD, 30, algorithm, driver)
    np.testing.assert_array_equal(as_array(got), expected)


def test_outputs_to_two_targets_interleaved_and_record_order(fmu_path, vd_path):
    """TerrainTrack feeds two vehicles, its connections alternating between them (the inputs of each
    gathered from the one getReal); records interleave the instances."""
    parameters, (bl, br) = start_values()
    parameters[VEHICLE2] = dict(parameters[VEHICLE])
    to_vehicle = [c for c in CONNECTIONS if c.source == TERRAIN]
    connections = [Connection(c.source, c.output, target, c.input, c.unit)
                   for c in to_vehicle for target in (VEHICLE, VEHICLE2)]
    connections += [c for c in CONNECTIONS if c.source == VEHICLE]
    fmus = {TERRAIN: fmu_path, VEHICLE: vd_path, VEHICLE2: vd_path}
    record = [(VEHICLE, "omega"), (TERRAIN, "F_left"), (VEHICLE2, "omega"), (VEHICLE, "u"), (VEHICLE2, "u"),
              (TERRAIN, "belt_left")]
    driver = belt_driver(bl, br)
    for algorithm in ("gauss-seidel", "jacobi"):
        got = CoSimulation(fmus, connections, parameters, H, record, algorithm=algorithm).run(20 * H, driver=driver)
        expected = plain_master(fmus, connections, parameters, record, 20, algorithm, driver)
        np.testing.assert_array_equal(as_array(got), expected)


@pytest.mark.parametrize("name, which, fails_from, status, message", [
    # setReal of terrain: exchange at initialisation, driver at t0, then driver and exchange per step
    (TERRAIN, 1, 7, 3, r"terrain: setReal at t = 0\.02 s returned error: "),      # the driver's commands
    (VEHICLE, 1, 4, 2, r"vehicle: setReal at t = 0\.02 s returned discard: "),    # an exchange
    # getReal of terrain: exchange and record at initialisation, then exchange and record per step
    (TERRAIN, 0, 7, 3, r"terrain: getReal at t = 0\.02 s returned error: "),      # an exchange
    (TERRAIN, 0, 8, 3, r"terrain: getReal at t = 0\.03 s returned error: "),      # recording after the step
])
def test_a_failed_get_or_set_stops_the_run(fmu_path, vd_path, tmp_path, monkeypatch, name, which, fails_from,
                                           status, message):
    """fmi2GetReal (which = 0) or fmi2SetReal (1) of one instance fails from its call ``fails_from`` on
    (a stand-in returning Discard or Error in place of the FMU's function)."""
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    c_functions = Instance.c_functions

    def failing(self):
        functions = list(c_functions(self))
        if self.name == name:
            real, calls = functions[which], []

            def fails_late(*args):
                calls.append(args)
                return status if len(calls) >= fails_from else real(*args)
            functions[which] = fails_late
        return tuple(functions)

    monkeypatch.setattr(master.Instance, "c_functions", failing)
    parameters, (bl, br) = start_values()
    sim = CoSimulation({TERRAIN: fmu_path, VEHICLE: vd_path}, CONNECTIONS, parameters, H, RECORD)
    with pytest.raises(CoSimulationError, match=message):  # (commands that change: set at every step)
        sim.run(10 * H, driver=lambda t: {(TERRAIN, "belt_left"): bl * (1 + t), (TERRAIN, "belt_right"): br})
    assert list(tmp_path.iterdir()) == []  # extraction folders removed


def test_constant_commands_are_set_once(fmu_path, vd_path, monkeypatch):
    # the FMU holds an input until it is set again, and no connection writes the belt speeds: the driver's
    # setReal on terrain happens at the start and when a command changes (at 5 H here), besides the
    # exchange of every step; the results are those of the plain master, which sets them at every step
    # (test_results_equal_a_plain_master), and bit for bit those of a run that sets them at every step
    c_functions = Instance.c_functions
    sets = []

    def counting(self):
        get, set_real, step = c_functions(self)
        if self.name != TERRAIN:
            return get, set_real, step

        def counted(component, vrs, n, values):
            sets.append(n)
            return set_real(component, vrs, n, values)
        return get, counted, step

    monkeypatch.setattr(master.Instance, "c_functions", counting)
    parameters, (bl, br) = start_values()
    sim = CoSimulation({TERRAIN: fmu_path, VEHICLE: vd_path}, CONNECTIONS, parameters, H, RECORD)
    held = sim.run(10 * H, driver=lambda t: {(TERRAIN, "belt_left"): bl if t < 4.5 * H else 0.9 * bl,
                                              (TERRAIN, "belt_right"): br})
    n_exchange = sum(1 for c in CONNECTIONS if c.target == TERRAIN)
    assert sets.count(2) == 2                 # the two belt speeds: at t0, and at 5 H when the left one changes
    assert sets.count(n_exchange) == 1 + 10   # the exchange: at initialisation and after every step
    expected = plain_master({TERRAIN: fmu_path, VEHICLE: vd_path}, CONNECTIONS, parameters, RECORD, 10,
                            "gauss-seidel", lambda t: {(TERRAIN, "belt_left"): bl if t < 4.5 * H else 0.9 * bl,
                                                       (TERRAIN, "belt_right"): br})
    np.testing.assert_array_equal(as_array(held), expected)


def test_driver_errors_name_the_variable(fmu_path, vd_path):
    parameters, _ = start_values()
    sim = CoSimulation({TERRAIN: fmu_path, VEHICLE: vd_path}, CONNECTIONS, parameters, H, RECORD)
    with pytest.raises(CoSimulationError, match="terrain: no variable 'belt_middle'"):
        sim.run(3 * H, driver=lambda t: {(TERRAIN, "belt_left"): 0.5, (TERRAIN, "belt_middle"): 0.5})


def test_commands_held_by_one_key_set_are_set_again_after_another_changed_them(fmu_path, vd_path):
    # the driver sets both belts, then the left one alone (to 0.9 of it), then both again at their first
    # values: the left belt must go back to its first value although the two-key commands did not change
    # since they were last set (the plain master, which sets every command every step, is the reference)
    parameters, (bl, br) = start_values()

    def driver(t):
        if 3 * H < t < 6.5 * H:
            return {(TERRAIN, "belt_left"): 0.9 * bl}
        return {(TERRAIN, "belt_left"): bl, (TERRAIN, "belt_right"): br}

    fmus = {TERRAIN: fmu_path, VEHICLE: vd_path}
    got = CoSimulation(fmus, CONNECTIONS, parameters, H, RECORD).run(10 * H, driver=driver)
    expected = plain_master(fmus, CONNECTIONS, parameters, RECORD, 10, "gauss-seidel", driver)
    np.testing.assert_array_equal(as_array(got), expected)
