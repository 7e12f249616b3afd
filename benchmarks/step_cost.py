"""Cost of one co-simulation step of TerrainTrack, against a pass-through pythonfmu FMU.

One "step" = setReal of all Real inputs, doStep, getReal of all Real outputs, through fmpy's
``fmpy.fmi2.FMU2Slave``. The reference is ``benchmarks/passthrough_slave.py`` (class PassThrough)
built with the numbers of Real inputs and Real outputs counted from TerrainTrack's model description;
its do_step only copies inputs to outputs in plain Python, so it measures what fmpy + pythonfmu cost
per step when the model does no work.

    .venv/bin/python benchmarks/step_cost.py [--steps K] [--rounds R] [--warmup N] [--constant]
                                             [--fmu PATH] [--profile | --no-profile]

By default both FMUs are built from the working tree into a temporary folder (``build_fmu.build``
for TerrainTrack), in a child process so that the builders' imports stay out of this process;
``--fmu build/TerrainTrack.fmu`` measures an existing FMU instead.

Loop, per FMU instance: instantiate, setupExperiment, enter/exit initialisation (parameters set in
initialisation mode), warm-up steps, then timed blocks of K steps (default 5000) with h = 0.01 s and
t = k*h from an integer counter. Inputs: the base case turning left at r' = 3 m (v_left = 0.6,
v_right = 1.4 m/s, W = 225 kN, B = 2.4 m, L = 3.3 m, b = 1 m); by default both crawler speeds are
scaled by 1 + 0.01 sin(2 pi t / 5 s) (r' stays 3 m, v varies by +-1 %), ``--constant`` holds them.
The pass-through gets the same six numbers. The configurations (pass-through, TerrainTrack at the
default cell count, at other cell counts, and with soil_state = false) are measured in R rounds
(default 5), one block of K steps each per round, in alternating order; the best and the median
round are reported (wall clock; the machine is shared).

Target: TerrainTrack / pass-through <= 3 at the default cell count (best rounds). The last line is
``step cost ratio: X.XX``. If the target is missed (or with ``--profile``), a step of the package
itself (``turntrac.terrain.TerrainModel.step`` and ``.ground_forces``, from fmu_src) is taken apart in
a child process: the inclusive wall time per step of its main functions (soil_cells.py, steady.py,
resistance.py, terrain.py), then
cProfile, for soil_state = true at the default cell count and for soil_state = false.
FMU instances are freed and every temporary folder (build, extracted FMUs) is removed at the end.
"""

import os

# one thread for any threaded numpy backend, before numpy is imported (also by the FMUs, in-process)
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS",
             "VECLIB_MAXIMUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import shutil  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
PASSTHROUGH_SCRIPT = HERE / "passthrough_slave.py"
PASSTHROUGH_MODULE = "passthrough_slave"   # module name inside the FMU (unique: not terraintrack_slave)

TARGET_RATIO = 3.0
H = 0.01                       # [s] communication step
CELL_COUNTS = (50, 100, 200, 400)
#: the base case turning left at r' = 3 m
BASE = {"v_left": 0.6, "v_right": 1.4, "W": 225e3, "B": 2.4, "L": 3.3, "b": 1.0,
        "belt_left": 0.6, "belt_right": 1.4, "w": 0.049, "yaw_rate": 0.8 / 2.4}
INPUT_ORDER = ("v_left", "v_right", "W", "B", "L", "b", "belt_left", "belt_right", "w", "yaw_rate")
VARY_AMPLITUDE = 0.01          # relative variation of both crawler speeds
VARY_PERIOD_STEPS = 500        # 5 s at h = 0.01 s


# --- building (child process) --------------------------------------------------------------------
def real_ports(md):
    """(Real inputs, Real outputs) of a model description, in value-reference order."""
    ins = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    return ins, outs


def build_worker(out_dir, terrain_fmu):
    """Child process: build TerrainTrack (unless given), count its Real ports, build the pass-through."""
    from fmpy import read_model_description

    out_dir = Path(out_dir)
    if terrain_fmu is None:
        sys.path.insert(0, str(ROOT))
        import build_fmu

        terrain_fmu = build_fmu.build("TerrainTrack", out_dir)
    ins, outs = real_ports(read_model_description(str(terrain_fmu)))
    from pythonfmu.builder import FmuBuilder

    sys.path.insert(0, str(HERE))
    import passthrough_slave

    src_dir = out_dir / "passthrough_src"
    src_dir.mkdir()
    script = src_dir / f"{PASSTHROUGH_MODULE}.py"
    script.write_text(passthrough_slave.source_with_counts(PASSTHROUGH_SCRIPT.read_text(), len(ins), len(outs)))
    sys.modules.pop(PASSTHROUGH_MODULE, None)  # the builder must import the copy with the counts
    sys.path.remove(str(HERE))
    pt = FmuBuilder.build_FMU(script, dest=out_dir)
    print(terrain_fmu)
    print(pt)
    return 0


def build_fmus(tmp, terrain_fmu):
    """Paths (TerrainTrack, pass-through) built by a child process into ``tmp``."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--_build", str(tmp)]
    if terrain_fmu is not None:
        cmd += ["--fmu", str(terrain_fmu)]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=str(ROOT))
    if done.returncode != 0:
        sys.stderr.write(done.stdout + done.stderr)
        raise SystemExit(f"building the FMUs failed (status {done.returncode})")
    lines = [ln for ln in done.stdout.splitlines() if ln.strip()]
    return Path(lines[-2]), Path(lines[-1])


# --- measuring -----------------------------------------------------------------------------------
class Instance:
    """One initialised FMU instance and its step loop."""

    def __init__(self, label, md, unzipdir, name, inputs, booleans=None, integers=None):
        from fmpy.fmi2 import FMU2Slave

        self.label = label
        ins, outs = real_ports(md)
        self.vr_in = [v.valueReference for v in ins]
        self.vr_out = [v.valueReference for v in outs]
        self.out_names = [v.name for v in outs]
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.alive = False
        self.fmu.instantiate()
        self.alive = True
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        by_name = {v.name: v for v in md.modelVariables}
        for n, value in (booleans or {}).items():
            self.fmu.setBoolean([by_name[n].valueReference], [value])
        for n, value in (integers or {}).items():
            self.fmu.setInteger([by_name[n].valueReference], [value])
        self.fmu.setReal(self.vr_in, inputs[0])
        self.fmu.exitInitializationMode()
        for n, value in (integers or {}).items():  # the parameter took
            got = self.fmu.getInteger([by_name[n].valueReference])[0]
            if got != value:
                raise RuntimeError(f"{label}: {n} = {got}, expected {value}")
        self.k = 0          # integer step counter: t = k*h
        self.last_in = self.last_out = None
        self.times = []     # seconds per timed block

    def run(self, inputs, n_steps, timed):
        """n_steps steps: setReal(all Real inputs), doStep(k*h, h), getReal(all Real outputs)."""
        fmu, vr_in, vr_out = self.fmu, self.vr_in, self.vr_out
        set_real, do_step, get_real = fmu.setReal, fmu.doStep, fmu.getReal
        period = len(inputs)
        k0 = self.k
        out = None
        t0 = time.perf_counter()
        for k in range(k0, k0 + n_steps):
            set_real(vr_in, inputs[k % period])
            do_step(k * H, H)
            out = get_real(vr_out)
        t1 = time.perf_counter()
        self.k = k0 + n_steps
        self.last_in, self.last_out = inputs[(self.k - 1) % period], out
        if timed:
            self.times.append(t1 - t0)

    def us_per_step(self, n_steps):
        per = [t / n_steps * 1e6 for t in self.times]
        return min(per), statistics.median(per)

    def close(self):
        if self.alive:
            self.alive = False
            try:
                self.fmu.terminate()
            finally:
                self.fmu.freeInstance()


def input_rows(constant):
    """One period of input rows (INPUT_ORDER: the crawler and belt speeds vary together)."""
    base = [BASE[n] for n in INPUT_ORDER]
    if constant:
        return [base]
    rows = []
    for j in range(VARY_PERIOD_STEPS):
        s = 1.0 + VARY_AMPLITUDE * math.sin(2.0 * math.pi * j / VARY_PERIOD_STEPS)
        rows.append([BASE["v_left"] * s, BASE["v_right"] * s] + base[2:6]
                    + [BASE["belt_left"] * s, BASE["belt_right"] * s] + base[8:])
    return rows


# --- profiling (child process) -------------------------------------------------------------------
#: functions timed inside a step (inclusive wall time), as module:qualname; missing ones are skipped
TIMED_SOIL_STATE = (
    "turntrac.terrain:TerrainModel.checkpoint", "turntrac.soil_cells:SoilCells.remap",
    "turntrac.soil_cells:SoilCells.advance", "turntrac.soil_cells:SoilCells._enter",
    "turntrac.soil_cells:fresh_fields", "turntrac.terrain:TerrainModel.outputs",
    "turntrac.soil_cells:SoilCells.outputs", "turntrac.resistance:shear_stress",
    "turntrac.soil_cells:_PowerLawQuadrature.__call__",
    "turntrac.steady:turning_forces", "turntrac.sinkage:contact_time", "turntrac.terrain:TerrainModel.ground_forces",
)
TIMED_ALGEBRAIC = (
    "turntrac.steady:steady_turn", "turntrac.sinkage:crawler_sinkage",
    "turntrac.resistance:motion_resistance_local_sinkage", "turntrac.resistance:cap_onset",
    "turntrac.resistance:_consistent_profile", "turntrac.resistance:_consistent_integral",
    "turntrac.resistance:_g_over_xm", "turntrac.steady:turning_forces", "turntrac.terrain:TerrainModel.ground_forces",
)


def _instrument(names):
    """Wrap the named functions (in every turntrac module that refers to them) with wall-clock
    accumulators; returns {name: [seconds, calls]} and an undo function."""
    import functools
    import importlib

    acc, undo = {}, []
    for name in names:
        mod_name, qual = name.split(":")
        try:
            owner = importlib.import_module(mod_name)
            parts = qual.split(".")
            for p in parts[:-1]:
                owner = getattr(owner, p)
            orig = getattr(owner, parts[-1])
        except (ImportError, AttributeError):
            continue
        slot = acc.setdefault(qual, [0.0, 0])

        def wrapper(*a, __orig=orig, __slot=slot, **k):
            t0 = time.perf_counter()
            try:
                return __orig(*a, **k)
            finally:
                __slot[0] += time.perf_counter() - t0
                __slot[1] += 1

        wrapper = functools.wraps(orig)(wrapper)
        if isinstance(owner, type):  # a method
            undo.append((owner, parts[-1], owner.__dict__[parts[-1]]))
            setattr(owner, parts[-1], wrapper)
        else:  # a module function: also where other modules imported it by name
            for m in [m for k, m in sys.modules.items() if k.startswith("turntrac") and m is not None]:
                for attr, val in list(vars(m).items()):
                    if val is orig:
                        undo.append((m, attr, val))
                        setattr(m, attr, wrapper)

    def restore():
        for obj, attr, val in reversed(undo):
            setattr(obj, attr, val)
    return acc, restore


def profile_worker(n_steps, n_cells):
    """Child process: where the time of TerrainModel.step and ground_forces (what the FMU's doStep asks of
    the package) goes, on the package in fmu_src (the FMU's code): inclusive wall time of its main
    functions, then cProfile."""
    import cProfile
    import pstats

    sys.path.insert(0, str(ROOT / "fmu_src"))
    from turntrac import CONSISTENT, SoilParameters
    from turntrac.terrain import TerrainModel

    # (vehicle inputs v_left .. b, coupling inputs belt_left .. yaw_rate) of each row (INPUT_ORDER)
    rows = [(tuple(r[:6]), tuple(r[6:])) for r in input_rows(False)]

    def step(m, j):
        """What the FMU's doStep asks of the package: the step, then the coupling forces."""
        vehicle, coupling = rows[j % len(rows)]
        m.ground_forces(m.step(H, *vehicle), *coupling, *vehicle[2:])

    def make(**kw):
        m = TerrainModel(SoilParameters(), CONSISTENT, 0.2, **kw)
        m.start(*rows[0][0])
        for j in range(200):  # warm-up
            step(m, j)
        return m

    def run(m, n):
        t0 = time.perf_counter()
        for j in range(n):
            step(m, j)
        return time.perf_counter() - t0

    for label, kw, names, n in ((f"soil_state = true, n_cells = {n_cells}", dict(n_cells=n_cells), TIMED_SOIL_STATE,
                                 n_steps),
                                ("soil_state = false", dict(soil_state=False), TIMED_ALGEBRAIC, max(n_steps // 4, 1))):
        m = make(**kw)
        plain = min(run(m, n) for _ in range(3)) / n * 1e6
        acc, restore = _instrument(names)
        try:  # best of 3 instrumented runs, with that run's accumulators
            timed, best_acc = math.inf, {}
            for _ in range(3):
                for slot in acc.values():
                    slot[:] = [0.0, 0]
                t = run(m, n) / n * 1e6
                if t < timed:
                    timed, best_acc = t, {k: list(v) for k, v in acc.items()}
            acc = best_acc
        finally:
            restore()
        print(f"TerrainModel.step + ground_forces, {label}: {plain:.1f} µs per step (package alone, best of 3 x {n} steps)")
        print(f"  inclusive wall time per step of its functions (best of 3 instrumented runs: {timed:.1f} µs/step; "
              f"nested entries are contained in the ones above them):")
        print(f"    {'function':<42} {'calls/step':>10} {'µs/step':>9} {'share':>7}")
        for qual, (sec, calls) in acc.items():
            if calls:
                print(f"    {qual:<42} {calls / n:>10.2f} {sec / n * 1e6:>9.1f} {sec / n * 1e6 / timed:>7.1%}")
        prof = cProfile.Profile()
        prof.enable()
        run(m, n)
        prof.disable()
        print(f"  cProfile, {n} steps, by own time (the profiler inflates small Python calls):")
        pstats.Stats(prof, stream=sys.stdout).strip_dirs().sort_stats("tottime").print_stats(12)
    return 0


def source_state():
    """HEAD commit of the working tree and whether the FMU sources differ from it."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=str(ROOT), timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "fmu_src", "build_fmu.py"],
                               capture_output=True, text=True, cwd=str(ROOT), timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head or 'unknown'}{' + uncommitted changes in fmu_src/build_fmu.py' if dirty else ''}"


def run_profile(n_steps, n_cells):
    cmd = [sys.executable, str(Path(__file__).resolve()), "--_profile", str(n_steps), "--_profile-cells",
           str(n_cells)]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=str(ROOT))
    sys.stdout.write(done.stdout)
    if done.returncode != 0:
        sys.stdout.write(done.stderr)


# --- main ----------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="steps per timed block (default 5000)")
    ap.add_argument("--rounds", type=int, default=5, help="timed rounds per configuration (default 5)")
    ap.add_argument("--warmup", type=int, default=200, help="untimed steps after initialisation (default 200)")
    ap.add_argument("--constant", action="store_true", help="hold the inputs constant (default: vary v by +-1%%)")
    ap.add_argument("--fmu", type=Path, default=None,
                    help="an existing TerrainTrack.fmu (default: build from the working tree into a temp dir)")
    prof = ap.add_mutually_exclusive_group()
    prof.add_argument("--profile", dest="profile", action="store_const", const=True, default=None,
                      help="profile a TerrainTrack step even if the target is met")
    prof.add_argument("--no-profile", dest="profile", action="store_const", const=False,
                      help="never profile")
    ap.add_argument("--_build", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--_profile", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--_profile-cells", type=int, default=200, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args._build is not None:
        return build_worker(args._build, args.fmu)
    if args._profile is not None:
        return profile_worker(args._profile, args._profile_cells)
    if args.steps < 1 or args.rounds < 1 or args.warmup < 0:
        ap.error("--steps and --rounds must be >= 1, --warmup >= 0")
    if args.fmu is not None and not args.fmu.is_file():
        ap.error(f"no such FMU: {args.fmu}")

    from fmpy import extract, read_model_description

    tmp = Path(tempfile.mkdtemp(prefix="step_cost_"))
    unzipdirs, instances = [], []
    try:
        built_from = source_state()  # before the build: what the build sees
        tt_path, pt_path = build_fmus(tmp, args.fmu.resolve() if args.fmu else None)
        md_tt, md_pt = read_model_description(str(tt_path)), read_model_description(str(pt_path))
        ins, outs = real_ports(md_tt)
        ins_pt, outs_pt = real_ports(md_pt)
        if (len(ins_pt), len(outs_pt)) != (len(ins), len(outs)):
            raise SystemExit(f"pass-through has {len(ins_pt)}/{len(outs_pt)} Real inputs/outputs, "
                             f"TerrainTrack {len(ins)}/{len(outs)}")
        if [v.name for v in ins] != list(INPUT_ORDER):
            raise SystemExit(f"unexpected TerrainTrack Real inputs {[v.name for v in ins]}")
        params = {v.name: v for v in md_tt.modelVariables}
        n_default = int(params["n_cells"].start)
        soil_default = str(params["soil_state"].start).lower() in ("true", "1")
        if not soil_default:
            raise SystemExit("TerrainTrack's soil_state does not default to true")

        # extracted inside the temp dir (removed at the end with everything else)
        dir_tt = extract(str(tt_path), unzipdir=str(tmp / "unzip_terraintrack"))
        dir_pt = extract(str(pt_path), unzipdir=str(tmp / "unzip_passthrough"))
        unzipdirs += [dir_tt, dir_pt]
        rows = input_rows(args.constant)

        def add(label, md, unzipdir, **kw):
            inst = Instance(label, md, unzipdir, f"i{len(instances)}", rows, **kw)
            instances.append(inst)
            return inst

        pt = add("pass-through", md_pt, dir_pt)
        tt = add(f"TerrainTrack n_cells = {n_default} (default)", md_tt, dir_tt)
        by_cells = {n_default: tt}
        for n in CELL_COUNTS:
            if n not in by_cells:
                by_cells[n] = add(f"TerrainTrack n_cells = {n}", md_tt, dir_tt, integers={"n_cells": n})
        steady = add("TerrainTrack soil_state = false", md_tt, dir_tt, booleans={"soil_state": False})

        for inst in instances:
            inst.run(rows, args.warmup, timed=False)
        for r in range(args.rounds):  # interleaved; the order alternates between rounds
            for inst in (instances if r % 2 == 0 else instances[::-1]):
                inst.run(rows, args.steps, timed=True)

        # sanity: the pass-through copies, TerrainTrack's outputs are finite and as expected
        if pt.last_out != [pt.last_in[k % len(ins)] for k in range(len(outs))]:
            raise SystemExit("pass-through outputs are not its inputs")
        for inst in instances[1:]:
            if not all(math.isfinite(x) for x in inst.last_out):
                raise SystemExit(f"{inst.label}: non-finite outputs")
        tt_out = dict(zip(tt.out_names, tt.last_out))
        st_out = dict(zip(steady.out_names, steady.last_out))

        results = {id(i): i.us_per_step(args.steps) for i in instances}
        pt_best, pt_med = results[id(pt)]
        tt_best, tt_med = results[id(tt)]
        ratio = tt_best / pt_best
        ratio_med = tt_med / pt_med

        try:
            ncpu = len(os.sched_getaffinity(0))
        except AttributeError:
            ncpu = os.cpu_count()
        load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
        import fmpy
        import numpy
        print(f"TerrainTrack step cost, python {platform.python_version()}, fmpy {fmpy.__version__}, "
              f"numpy {numpy.__version__}; {ncpu} CPU(s) available, load average {load[0]:.2f}")
        print(f"FMUs: {args.fmu if args.fmu else f'TerrainTrack built from the working tree at {built_from}'}; "
              f"pass-through {PASSTHROUGH_MODULE}.PassThrough with the same {len(ins)} Real inputs and "
              f"{len(outs)} Real outputs")
        print(f"step = setReal({len(ins)}) + doStep + getReal({len(outs)}) via fmpy FMU2Slave; h = {H} s, "
              f"t = k*h; {args.warmup} warm-up steps; {args.rounds} interleaved rounds x {args.steps} steps")
        print("inputs: base case, left turn r' = 3 m (v_left 0.6, v_right 1.4 m/s, W 225 kN, B 2.4, L 3.3, "
              "b 1.0 m); " + ("held constant" if args.constant else
                              f"both speeds x (1 + {VARY_AMPLITUDE:g} sin(2 pi t / {VARY_PERIOD_STEPS * H:g} s))"))
        print(f"TerrainTrack at the end (default): F_i = {tt_out['F_i']:.6g} N, F_o = {tt_out['F_o']:.6g} N, "
              f"Z_i = {tt_out['Z_i']:.6g} m; soil_state = false: F_i = {st_out['F_i']:.6g} N, "
              f"F_o = {st_out['F_o']:.6g} N")
        print()
        print(f"{'configuration':<40} {'best µs/step':>13} {'median µs/step':>15} {'best / pass-through':>20}")
        for inst in instances:
            b, m = results[id(inst)]
            print(f"{inst.label:<40} {b:>13.1f} {m:>15.1f} {b / pt_best:>20.2f}")
        print()
        print("TerrainTrack step cost by cell count (soil_state = true):")
        print(f"{'n_cells':>8} {'best µs/step':>13} {'median µs/step':>15} {'model part µs':>14} "
              f"{'/ pass-through':>15}")
        for n in sorted(by_cells):
            b, m = results[id(by_cells[n])]
            print(f"{n:>8d} {b:>13.1f} {m:>15.1f} {b - pt_best:>14.1f} {b / pt_best:>15.2f}"
                  + ("   (default)" if n == n_default else ""))
        b, m = results[id(steady)]
        print(f"{'steady':>8} {b:>13.1f} {m:>15.1f} {b - pt_best:>14.1f} {b / pt_best:>15.2f}"
              "   (soil_state = false, algebraic formulas)")
        print("(model part = TerrainTrack best - pass-through best: the cost above fmpy + pythonfmu)")
        print()
        print(f"pass-through: best {pt_best:.1f} µs/step, median {pt_med:.1f} µs/step")
        print(f"TerrainTrack (n_cells = {n_default}, soil_state = true): best {tt_best:.1f} µs/step, "
              f"median {tt_med:.1f} µs/step")
        print(f"ratio TerrainTrack / pass-through: best {ratio:.2f}, median {ratio_med:.2f}")
        met = ratio <= TARGET_RATIO
        print(f"target ratio <= {TARGET_RATIO:g}: {'met' if met else 'NOT met'}")
    finally:
        for inst in instances:
            try:
                inst.close()
            except Exception as err:  # keep cleaning up
                print(f"closing {inst.label}: {err}", file=sys.stderr)
        for d in unzipdirs:
            shutil.rmtree(d, ignore_errors=True)
        shutil.rmtree(tmp, ignore_errors=True)

    if args.profile or (args.profile is None and not met):
        print()
        print("profile of a TerrainTrack step (package turntrac from fmu_src, child process):")
        run_profile(2000, n_default)
        print()
    print(f"step cost ratio: {ratio:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
