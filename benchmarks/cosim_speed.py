"""Speed of the coupled co-simulation (TerrainTrack + VehicleDynamics) and the harness's own cost per step.

    .venv/bin/python benchmarks/cosim_speed.py [--duration S] [--step H] [--bare-steps N] [--build DIR]

1. Full runs: the base-case turn (W = 225 kN, B = 2.4 m, L = 3.3 m, b = 1 m, S0 = 0.2 m; left turn
   r' = 3 m at v = 1 m/s, ideal thrust law) for ``--duration`` (default 600 s) at ``--step`` (default
   0.01 s: 60 000 macro steps of two FMUs) with ``harness.scenarios.turn`` (progress off), ``--full-runs``
   times (default 3: the machine is shared, and one whole run of some 6 s varies by 10-20 % with what
   else runs). Prints each wall time and the real-time factor (simulated time / wall time) of the fastest
   run, the target's figure, and of the median one. Wall time includes loading and
   instantiating the FMUs; their cost is shown separately (a 1-step run, best of three after a warm-up
   one: the first run in the process also imports the FMUs' Python code) and left out of the costs per
   macro step.
2. Bare loops in the same process, on freshly instantiated FMUs (``harness.master.Instance``) with the
   same start values as ``scenarios.run`` and the same initialisation exchange: per macro step setReal of
   the driver inputs (belt_left, belt_right) on TerrainTrack, doStep TerrainTrack, getReal of its 10
   coupling outputs, setReal of them on VehicleDynamics, doStep VehicleDynamics, getReal of its 4
   outputs, setReal of them on TerrainTrack; ``--bare-steps`` (default 5000) steps. (b) through fmpy's
   FMU2Slave (getReal/setReal/doStep, lists in and out), (c) on the C functions with value-reference
   arrays and value buffers prepared once (``Instance.c_functions``, as the harness does), statuses
   checked. Neither records. The time inside each doStep is accumulated separately.
3. Harness overhead per macro step = (full run per step) - (bare loop per step), in µs, against (b) and
   (c). Since the machine may be shared, the harness (a) and the bare loops (b), (c) are also compared
   over ``--bare-steps`` steps each in 3 alternating rounds (best round of each); the doSteps, most of
   the cost and of its noise, are left out in a second column: "outside the doSteps" of (a) comes from
   a separate run with a timer around every fmi2DoStep the harness calls (:func:`timed_run`). The doStep
   costs shown are those of the best round of (b). As a hint of where the harness overhead goes: the
   cost of its per-step recording (one getReal per FMU of its ``len(RECORD)`` recorded variables, on
   the C functions into prepared buffers; and through FMU2Slave.getReal) measured on the bare instances.

Target: real-time factor >= 100 (the fastest of the full runs). Wall clock (time.perf_counter); the machine may
be shared.
The last line is ``real-time factor: X``.
"""

import os

# one thread for any threaded numpy backend, before numpy is imported (also by the FMUs, in-process)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import ctypes  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# (the harness imports numpy: after the thread settings above)
from harness.coupling import CONNECTIONS, TERRAIN, VEHICLE  # noqa: E402
from harness import master  # noqa: E402
from harness.master import Instance  # noqa: E402
from harness.scenarios import RECORD, Setup, belts_for_turn, turn  # noqa: E402

TARGET = 100.0   # real-time factor
RADIUS = 3.0     # [m] left turn
SPEED = 1.0      # [m/s]
ROUNDS = 3       # alternating rounds of the short harness / bare comparison


def start_values(setup, radius, speed):
    """({TerrainTrack start values}, {VehicleDynamics start values}, (belt_left, belt_right)) exactly as
    ``harness.scenarios.run`` sets them for ``turn(setup, radius, speed)``."""
    bl, br = belts_for_turn(speed, radius, setup.B)
    u0, om0 = 0.5 * (bl + br), (br - bl) / setup.B
    geometry = dict(W=setup.W, B=setup.B, L=setup.L, b=setup.b)
    terrain = dict(geometry, S0=setup.S0, thrust_law=setup.thrust_law, as_printed=setup.as_printed,
                   v_left=bl, v_right=br, belt_left=bl, belt_right=br, w=0.0, yaw_rate=om0)
    terrain.update(setup.terrain_parameters)
    vehicle = dict(W=setup.W, B=setup.B, L=setup.L, S0=setup.S0, u0=u0, omega0=om0)
    vehicle.update(setup.vehicle_parameters)
    return terrain, vehicle, (bl, br)


def full_run(setup, duration):
    """Wall time [s] of harness.scenarios.turn over ``duration`` and its result."""
    t0 = time.perf_counter()
    result = turn(setup, RADIUS, SPEED, duration, progress=False)
    return time.perf_counter() - t0, result


def timed_run(setup, duration):
    """``full_run`` with a timer around every fmi2DoStep the harness calls (``Instance.c_functions``
    wrapped for the run). Returns (time per macro step outside the doSteps [s], wall time of the stepping
    [s]): from the start of the first doStep to the end of the last one, less the time inside the doSteps,
    over the macro steps in between."""
    inside, span = [0.0], [None, None]
    clock = time.perf_counter
    c_functions = master.Instance.c_functions

    def timed(self):
        get, set_, do_step = c_functions(self)

        def step(*args):
            a = clock()
            status = do_step(*args)
            b = clock()
            inside[0] += b - a
            span[0] = a if span[0] is None else span[0]
            span[1] = b
            return status
        return get, set_, step

    master.Instance.c_functions = timed
    try:
        n = round(duration / setup.step)
        turn(setup, RADIUS, SPEED, (n + 1) * setup.step, progress=False)
    finally:
        master.Instance.c_functions = c_functions
    stepping = span[1] - span[0]  # n macro steps and the two doSteps of the last one
    return (stepping - inside[0]) / n, stepping


def bare_loop(setup, n_steps, raw=False):
    """Bare fmpy calls doing the harness's work for n_steps macro steps. Returns a dict of timings [s]
    and the final VehicleDynamics outputs (for a sanity check against the full run)."""
    terrain_start, vehicle_start, (bl, br) = start_values(setup, RADIUS, SPEED)
    tt, vd = Instance(TERRAIN, setup.terrain_fmu), Instance(VEHICLE, setup.vehicle_fmu)
    try:
        for inst, values in ((tt, terrain_start), (vd, vehicle_start)):
            inst.instantiate()
            inst.fmu.setupExperiment(startTime=0.0)
            inst.set(values)
            inst.fmu.enterInitializationMode()
        tt_out = [tt.vr(c.output) for c in CONNECTIONS if c.source == TERRAIN]   # 10
        vd_in = [vd.vr(c.input) for c in CONNECTIONS if c.source == TERRAIN]
        vd_out = [vd.vr(c.output) for c in CONNECTIONS if c.source == VEHICLE]   # 4
        tt_in = [tt.vr(c.input) for c in CONNECTIONS if c.source == VEHICLE]
        belts = [tt.vr("belt_left"), tt.vr("belt_right")]
        # initialisation exchange in stepping order, as CoSimulation.run
        tt.fmu.exitInitializationMode()
        vd.fmu.setReal(vd_in, tt.fmu.getReal(tt_out))
        vd.fmu.exitInitializationMode()
        tt.fmu.setReal(tt_in, vd.fmu.getReal(vd_out))

        h, commands = setup.step, [bl, br]
        clock = time.perf_counter
        t_tt = t_vd = 0.0
        if raw:  # the same calls on the C functions, arrays prepared once (as harness.master does)
            keep = []

            def array(c_type, values):
                a = (c_type * len(values))(*values)
                keep.append(a)
                return ctypes.addressof(a)

            (tt_get, tt_set, tt_step), (vd_get, vd_set, vd_step) = tt.c_functions(), vd.c_functions()
            tt_c, vd_c = tt.fmu.component, vd.fmu.component
            a_belts, a_tt_out, a_vd_in = array(ctypes.c_uint, belts), array(ctypes.c_uint, tt_out), array(ctypes.c_uint, vd_in)
            a_vd_out, a_tt_in = array(ctypes.c_uint, vd_out), array(ctypes.c_uint, tt_in)
            n_belts, n_tt, n_vd = len(belts), len(tt_out), len(vd_out)
            commands_buf = (ctypes.c_double * n_belts)()
            a_cmd, a_tt_val, a_vd_val = (ctypes.addressof(commands_buf), array(ctypes.c_double, [0.0] * n_tt),
                                         array(ctypes.c_double, [0.0] * n_vd))
            t0 = clock()
            for k in range(n_steps):
                t = k * h
                commands_buf[:] = commands
                if tt_set(tt_c, a_belts, n_belts, a_cmd) > 1:
                    raise RuntimeError("setReal failed")
                a = clock()
                status = tt_step(tt_c, t, h, 1)
                b = clock()
                if status > 1 or tt_get(tt_c, a_tt_out, n_tt, a_tt_val) > 1 or vd_set(vd_c, a_vd_in, n_tt, a_tt_val) > 1:
                    raise RuntimeError("TerrainTrack step or exchange failed")
                c = clock()
                status = vd_step(vd_c, t, h, 1)
                d = clock()
                if status > 1 or vd_get(vd_c, a_vd_out, n_vd, a_vd_val) > 1 or tt_set(tt_c, a_tt_in, n_vd, a_vd_val) > 1:
                    raise RuntimeError("VehicleDynamics step or exchange failed")
                t_tt += b - a
                t_vd += d - c
            loop = clock() - t0
        else:
            tt_fmu, vd_fmu = tt.fmu, vd.fmu
            t0 = clock()
            for k in range(n_steps):
                t = k * h
                tt_fmu.setReal(belts, commands)
                a = clock()
                tt_fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                b = clock()
                vd_fmu.setReal(vd_in, tt_fmu.getReal(tt_out))
                c = clock()
                vd_fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                d = clock()
                tt_fmu.setReal(tt_in, vd_fmu.getReal(vd_out))
                t_tt += b - a
                t_vd += d - c
            loop = clock() - t0

        # the harness's recording per step: one getReal per FMU of its recorded variables, on the C function
        # into a prepared buffer (as harness.master does), and through FMU2Slave.getReal
        grouped = [(inst, [inst.vr(v) for i, v in RECORD if i == inst.name]) for inst in (tt, vd)]
        keep = []
        prepared = []
        for inst, refs in grouped:
            vrs, buf = (ctypes.c_uint * len(refs))(*refs), (ctypes.c_double * len(refs))()
            keep += [vrs, buf]
            prepared.append((inst.c_functions()[0], inst.fmu.component, ctypes.addressof(vrs), len(refs),
                             ctypes.addressof(buf)))
        n_rec, record, hl_record = min(n_steps, 1000), float("inf"), float("inf")
        for _ in range(3):  # best of three blocks (the machine may be shared)
            t0 = clock()
            for _ in range(n_rec):
                for get, component, vrs, n, address in prepared:
                    if get(component, vrs, n, address) > 1:
                        raise RuntimeError("getReal failed")
            record = min(record, (clock() - t0) / n_rec)
            t0 = clock()
            for _ in range(n_rec):
                [x for inst, refs in grouped for x in inst.fmu.getReal(refs)]
            hl_record = min(hl_record, (clock() - t0) / n_rec)
        final = dict(zip(("v_left", "v_right", "w", "omega"), vd.fmu.getReal(vd_out)))
    finally:
        tt.close()
        vd.close()
    return dict(loop=loop, tt=t_tt, vd=t_vd, record=record, hl_record=hl_record), final


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--duration", type=float, default=600.0, help="simulated time of the full run [s] (default 600)")
    p.add_argument("--step", type=float, default=0.01, help="communication step [s] (default 0.01)")
    p.add_argument("--bare-steps", type=int, default=5000, help="macro steps of the bare fmpy loop (default 5000)")
    p.add_argument("--full-runs", type=int, default=3,
                   help="whole runs of --duration; the real-time factor is that of the fastest (default 3)")
    p.add_argument("--build", default=str(ROOT / "build"), help="folder of the two FMUs (default: build/)")
    args = p.parse_args(argv)
    build = Path(args.build)
    setup = Setup(thrust_law=1, step=args.step, terrain_fmu=build / "TerrainTrack.fmu",
                  vehicle_fmu=build / "VehicleDynamics.fmu")
    for path in (setup.terrain_fmu, setup.vehicle_fmu):
        if not path.is_file():
            print(f"no FMU at {path}: build them with python build_fmu.py", file=sys.stderr)
            return 1
    steps = round(args.duration / args.step)
    print(f"Python {platform.python_version()}, {platform.machine()}; OMP_NUM_THREADS = {os.environ['OMP_NUM_THREADS']}")
    print(f"base-case turn r' = {RADIUS:g} m at v = {SPEED:g} m/s, ideal thrust law; {args.duration:g} s at "
          f"h = {args.step:g} s = {steps} macro steps of TerrainTrack + VehicleDynamics")

    # a 1-step run: loading, extraction, instantiation, teardown; the first one in the process also imports
    # the FMUs' Python code, so it is a warm-up and the fixed cost is the best of the next three
    full_run(setup, args.step)
    fixed = min(full_run(setup, args.step)[0] for _ in range(3))
    walls = []
    for _ in range(max(1, args.full_runs)):  # the machine is shared: the least disturbed of a few whole runs
        wall, result = full_run(setup, steps * args.step)
        walls.append(wall)
    wall = min(walls)
    rtf = steps * args.step / wall
    per_full = (wall - fixed) / steps
    print(f"full runs (harness.scenarios.turn): wall {', '.join(f'{w:.2f}' for w in walls)} s for "
          f"{steps * args.step:g} s simulated each (of which ≈ {fixed:.2f} s loading/instantiating/freeing the two "
          f"FMUs); real-time factor best {rtf:.1f}, median {steps * args.step / statistics.median(walls):.1f}")
    end = result[-1]
    print(f"  end state: omega {end['omega']:.6f} rad/s, u {end['u']:.6f} m/s, thrust right "
          f"{end['thrust_right'] * 1e-3:.2f} kN (steady F_right {end['F_right'] * 1e-3:.2f} kN)")

    n_bare = max(1, args.bare_steps)
    bare, final = bare_loop(setup, n_bare)
    per_bare = bare["loop"] / n_bare
    k = min(n_bare, steps)
    drift = max(abs(final[n] - result[n][k]) for n in ("v_left", "v_right", "w", "omega"))
    print(f"bare fmpy loop, {n_bare} macro steps on fresh FMUs: {bare['loop']:.2f} s "
          f"(matches the full run at step {k} within {drift:.1e})")
    # the same comparison on equal footing: harness and bare loops over n_bare steps, alternately, best of
    # ROUNDS rounds (a shared machine slows either one at random); the costs outside the doSteps are less
    # noisy than the totals, of which the doSteps are most
    best = dict(a=float("inf"), a_out=float("inf"), b=per_bare, c=float("inf"))
    raw = None
    for _ in range(ROUNDS):
        w_short, _ = full_run(setup, n_bare * args.step)
        best["a"] = min(best["a"], (w_short - fixed) / n_bare)
        best["a_out"] = min(best["a_out"], timed_run(setup, n_bare * args.step)[0])
        b_short, _ = bare_loop(setup, n_bare)
        if b_short["loop"] / n_bare < best["b"]:
            best["b"], bare = b_short["loop"] / n_bare, b_short
        c_short, _ = bare_loop(setup, n_bare, raw=True)
        if c_short["loop"] / n_bare < best["c"]:
            best["c"], raw = c_short["loop"] / n_bare, c_short
    us = 1e6
    print("cost per macro step [µs]:")
    print(f"  (a) full run (harness, fastest)   {per_full * us:8.1f}   (incl. loading: {wall / steps * us:.1f})")
    print(f"  (b) bare fmpy calls               {per_bare * us:8.1f}")
    print(f"  harness overhead (a) - (b)        {(per_full - per_bare) * us:8.1f}   "
          f"({100 * (per_full - per_bare) / per_full:.0f} % of (a))")

    def outside(r):
        return (r["loop"] - r["tt"] - r["vd"]) / n_bare

    per_full, per_bare = best["a"], best["b"]
    print(f"best of {ROUNDS} alternating rounds of {n_bare} steps each:    total   outside the doSteps")
    print(f"  (a) harness                       {per_full * us:8.1f}   {best['a_out'] * us:8.1f}")
    print(f"  (b) bare fmpy calls (FMU2Slave)   {per_bare * us:8.1f}   {outside(bare) * us:8.1f}")
    print(f"      of which TerrainTrack doStep  {bare['tt'] / n_bare * us:8.1f}")
    print(f"      of which VehicleDyn. doStep   {bare['vd'] / n_bare * us:8.1f}")
    print(f"  (c) bare C calls (prepared arrays){best['c'] * us:8.1f}   {outside(raw) * us:8.1f}")
    print(f"  harness overhead (a) - (b)        {(per_full - per_bare) * us:8.1f}   "
          f"{(best['a_out'] - outside(bare)) * us:8.1f}")
    print(f"  harness overhead (a) - (c)        {(per_full - best['c']) * us:8.1f}   "
          f"{(best['a_out'] - outside(raw)) * us:8.1f}")
    print(f"      of which recording, {len(RECORD)} values, one getReal per FMU: {raw['record'] * us:.1f} "
          f"(through FMU2Slave.getReal: {raw['hl_record'] * us:.1f})")
    print(f"  bare-loop ceiling on the real-time factor: {args.step / per_bare:.1f}; "
          f"doSteps alone: {args.step * n_bare / (bare['tt'] + bare['vd']):.1f}")
    print(f"target: real-time factor >= {TARGET:g}: {'met' if rtf >= TARGET else 'NOT met'}")
    print(f"real-time factor: {rtf:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
