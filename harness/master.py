"""A fixed-step co-simulation master on fmpy's FMU2Slave.

Connections are data (:class:`Connection`), checked against both model descriptions (names, causality,
units) before the first step. Each macro step k (time t = t0 + k·h from the integer counter):

1. set inputs: the driver's commands at t;
2. step the FMUs: ``gauss-seidel`` (default) in the given order, each FMU's outputs passed on right after
   its step (TerrainTrack first, so that the vehicle receives the ground forces linearised at its own
   current velocities); ``jacobi`` all from the values of the last exchange, as OSP's fixed-step
   algorithm (libcosim) does;
3. exchange the connected outputs (after each step, or after all steps);
4. record.

Instantiation and initialisation go through fmpy's FMU2Slave. The per-step calls go straight to each
FMU's fmi2SetReal, fmi2DoStep and fmi2GetReal (:meth:`Instance.c_functions`) on value-reference arrays and
value buffers prepared once per run: an exchange is one getReal of the source's connected outputs into a
buffer and, per target, one setReal from it; recording is one getReal per instance, straight into that
instance's row of a preallocated block; the driver's commands are copied into a buffer (one setReal per
instance, the plan cached per set of keys; commands to Integer or Boolean inputs go through
:meth:`Instance.set`). The FMUs see the same calls, in the same order, with the same values, as with
FMU2Slave's getReal/setReal/doStep.

A Discard or Error status of any FMI call stops the run with the instance, the call, the time and the
FMU's logged message (:class:`CoSimulationError`). Extraction folders are removed whatever happens.
"""

import atexit
import csv
import shutil
import uuid
from ctypes import CFUNCTYPE, addressof, byref, c_double, c_int, c_size_t, c_uint, c_void_p, sizeof
from dataclasses import dataclass

import numpy as np


def _release_pythonfmu():
    """pythonfmu 0.7.0's exit-time write after free (harness/ssp.py, release_pythonfmu): made harmless
    in every process that loads FMUs through this master."""
    from .ssp import release_pythonfmu

    release_pythonfmu()


atexit.register(_release_pythonfmu)


@dataclass(frozen=True)
class Connection:
    """An output of one FMU instance feeding an input of another, with the unit both must declare."""

    source: str
    output: str
    target: str
    input: str
    unit: str


class CoSimulationError(RuntimeError):
    """A failed FMI call or a connection that does not fit the model descriptions."""


def _progress(iterable, total, enabled, desc):
    if not enabled:
        return iterable
    try:
        from tqdm import tqdm
    except ImportError:  # a plain progress line every 5 %
        return _PlainProgress(iterable, total, desc)
    return tqdm(iterable, total=total, desc=desc, unit="step", mininterval=0.5)


class _PlainProgress:
    def __init__(self, iterable, total, desc):
        self.iterable, self.total, self.desc = iterable, total, desc

    def __iter__(self):
        import sys

        every = max(self.total // 20, 1)
        for k, item in enumerate(self.iterable):
            if k % every == 0:
                print(f"\r{self.desc}: {100 * k // self.total:3d} %", end="", file=sys.stderr, flush=True)
            yield item
        print(f"\r{self.desc}: 100 %", file=sys.stderr)


#: fmi2GetReal / fmi2SetReal (component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) and
#: fmi2DoStep (component, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint),
#: all pointers passed as addresses.
_GET_SET_REAL = CFUNCTYPE(c_int, c_void_p, c_void_p, c_size_t, c_void_p)
_DO_STEP = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)
_WARNING = 1  # fmi2Warning: a status above it stops the run
_STATUS = {1: "warning", 2: "discard", 3: "error", 4: "fatal"}
_DOUBLE = sizeof(c_double)

#: instance name -> list of (status, message). fmpy's logger proxy keeps one Python logger per process,
#: so every instance uses the same callback, which files each message under the instance that sent it.
_MESSAGES = {}
_LOGGER = None


def _log_to_instance(component, instance, status, category, message):
    _MESSAGES.setdefault(instance.decode("utf-8", "replace"), []).append(
        (status, message.decode("utf-8", "replace")))


class Instance:
    """One FMU instance: extraction, instantiation with a logger that keeps the messages, access by name."""

    def __init__(self, name, path):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.name, self.path = name, str(path)
        self.md = read_model_description(self.path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.dir = extract(self.path)
        self.instance_name = f"{name}-{uuid.uuid4().hex[:8]}"  # unique in the process, for the logger
        self.messages = _MESSAGES.setdefault(self.instance_name, [])
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.instance_name)
        self._alive = False

    def _callbacks(self):
        global _LOGGER
        from fmpy import calloc, free
        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy.logging import addLoggerProxy

        if _LOGGER is None:
            _LOGGER = fmi2CallbackLoggerTYPE(_log_to_instance)
        cb = fmi2CallbackFunctions()
        cb.logger = _LOGGER
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))
        self._cb = cb  # the ctypes callbacks must live as long as the instance
        return cb

    def instantiate(self):
        self.fmu.instantiate(callbacks=self._callbacks(), loggingOn=True)
        self._alive = True

    def c_functions(self):
        """(fmi2GetReal, fmi2SetReal, fmi2DoStep) of this instance's library, as ctypes functions that take
        the component and every array as an address (int) and return the fmi2Status: the master's per-step
        calls, on buffers prepared once (no conversion of Python lists per call)."""
        dll = self.fmu.dll
        return (_GET_SET_REAL(("fmi2GetReal", dll)), _GET_SET_REAL(("fmi2SetReal", dll)),
                _DO_STEP(("fmi2DoStep", dll)))

    def vr(self, name):
        try:
            return self.vars[name].valueReference
        except KeyError:
            raise CoSimulationError(f"{self.name}: no variable {name!r} in {self.path}") from None

    def set(self, values):
        """Set variables by name (Real, Integer or Boolean, as declared)."""
        by_type = {}
        for name, value in values.items():
            by_type.setdefault(self.vars[name].type if name in self.vars else None, []).append((name, value))
        for kind, items in by_type.items():
            refs = [self.vr(n) for n, _ in items]
            if kind == "Real":
                self.fmu.setReal(refs, [float(v) for _, v in items])
            elif kind == "Integer":
                self.fmu.setInteger(refs, [int(v) for _, v in items])
            elif kind == "Boolean":
                self.fmu.setBoolean(refs, [bool(v) for _, v in items])
            else:
                raise CoSimulationError(f"{self.name}: no variable {items[0][0]!r} in {self.path}")

    def get_real(self, refs):
        return self.fmu.getReal(refs)

    def last_message(self):
        bad = [m for s, m in self.messages if s >= 2]
        return bad[-1] if bad else (self.messages[-1][1] if self.messages else "no message logged")

    def close(self):
        try:
            if self._alive:
                self.fmu.terminate()
                self.fmu.freeInstance()
        except Exception:  # a failed instance may refuse to terminate; it is freed with the library
            pass
        finally:
            self._alive = False
            _MESSAGES.pop(self.instance_name, None)
            shutil.rmtree(self.dir, ignore_errors=True)


def check_connections(instances, connections):
    """Problems of the connections against the model descriptions (empty list when they fit)."""
    problems = []
    for c in connections:
        for side, inst_name, var_name, causality in (("source", c.source, c.output, "output"),
                                                     ("target", c.target, c.input, "input")):
            inst = instances.get(inst_name)
            if inst is None:
                problems.append(f"{c}: no FMU instance {inst_name!r}")
                continue
            var = inst.vars.get(var_name)
            if var is None:
                problems.append(f"{c}: {inst_name} has no variable {var_name!r}")
                continue
            if var.causality != causality:
                problems.append(f"{c}: {inst_name}.{var_name} has causality {var.causality!r}, not {causality!r}")
            if var.type != "Real":
                problems.append(f"{c}: {inst_name}.{var_name} is {var.type}, not Real")
            if (var.unit or "") != c.unit:
                problems.append(f"{c}: {inst_name}.{var_name} has unit {var.unit!r}, the connection says {c.unit!r}")
    targets = [(c.target, c.input) for c in connections]
    for t in set(targets):
        if targets.count(t) > 1:
            problems.append(f"{t[0]}.{t[1]} is the target of {targets.count(t)} connections")
    return problems


class CoSimulation:
    """Fixed-step co-simulation of FMU instances.

    Parameters
    ----------
    fmus : dict
        instance name -> path of the FMU, in stepping order.
    connections : sequence of Connection
    parameters : dict
        instance name -> {variable: value}, set before initialisation (parameters and input starts).
    step : float
        Communication step h [s], > 0.
    record : sequence of (instance, variable)
        Real variables recorded after every macro step (and at the start time).
    """

    def __init__(self, fmus, connections, parameters, step, record, algorithm="gauss-seidel"):
        if not step > 0:
            raise CoSimulationError(f"step = {step!r} s is outside its valid range (0, inf) s")
        if algorithm not in ("gauss-seidel", "jacobi"):
            raise CoSimulationError(f"algorithm = {algorithm!r} is not one of 'gauss-seidel', 'jacobi'")
        self.algorithm = algorithm
        self.paths, self.connections = dict(fmus), tuple(connections)
        self.parameters = {k: dict(v) for k, v in parameters.items()}
        self.step, self.record = float(step), tuple(record)

    def run(self, stop_time, driver=None, start_time=0.0, progress=False):
        """Run to ``stop_time`` [s]. ``driver(t)`` returns {(instance, input): value} set before each step.

        Returns a numpy structured array with ``time`` and one field ``instance.variable`` per recorded
        variable, one row per communication point from the start time.
        """
        n_steps = int(round((stop_time - start_time) / self.step))
        if n_steps < 1 or abs(start_time + n_steps * self.step - stop_time) > 1e-9 * max(1.0, abs(stop_time)):
            raise CoSimulationError(f"stop_time - start_time = {stop_time - start_time!r} s is not a positive "
                                    f"multiple of the step {self.step!r} s")
        instances = {}
        try:
            for name, path in self.paths.items():
                instances[name] = Instance(name, path)
            problems = check_connections(instances, self.connections)
            for name, values in self.parameters.items():
                for var in values:
                    if name not in instances or var not in instances[name].vars:
                        problems.append(f"parameter {name}.{var}: no such variable")
            for inst_name, var in self.record:
                if inst_name not in instances or var not in instances[inst_name].vars:
                    problems.append(f"recorded {inst_name}.{var}: no such variable")
            if problems:
                raise CoSimulationError("connections do not fit the model descriptions:\n  " + "\n  ".join(problems))
            order = list(instances)
            # initialisation: parameters and input starts, then the connected outputs at t0
            for inst in instances.values():
                inst.instantiate()
                self._call(inst, "setupExperiment", startTime=start_time)
                if inst.name in self.parameters:
                    self._set(inst, self.parameters[inst.name])
                self._call(inst, "enterInitializationMode")
            # the per-step calls' plans, on the instantiated FMUs (components)
            funcs = {name: instances[name].c_functions() for name in order}
            keep = []  # the ctypes / numpy buffers whose addresses the plans hold
            plan = {name: self._plan(instances, funcs, name, keep) for name in order}
            # recording: one getReal per instance per step, straight into its rows of a block (n_steps + 1,
            # number of its recorded variables); the blocks' columns are put in place at the end
            rec_groups = {}
            for col, (i, v) in enumerate(self.record, start=1):
                refs, cols = rec_groups.setdefault(i, ([], []))
                refs.append(instances[i].vr(v))
                cols.append(col)
            blocks = [(np.empty((n_steps + 1, len(refs))), cols) for refs, cols in rec_groups.values()]
            rec = tuple((instances[i], funcs[i][0], instances[i].fmu.component, _vr_array(refs, keep), len(refs),
                         block.ctypes.data, block.strides[0])
                        for (i, (refs, _)), (block, _) in zip(rec_groups.items(), blocks))
            drive = None if driver is None else self._driver(instances, funcs, keep)

            seidel = self.algorithm == "gauss-seidel"
            for name in order:  # exit in stepping order; outputs of each feed the next (Gauss-Seidel)
                self._call(instances[name], "exitInitializationMode")
                if seidel:
                    self._exchange(plan[name], None)
            if not seidel:
                for name in order:
                    self._exchange(plan[name], None)
            if driver is not None:
                drive(driver(start_time), start_time)
            self._record(rec, 0, start_time)

            # per macro step: (instance, fmi2DoStep, component, exchanges right after its step); Jacobi: all
            # exchanges after the last step (the same calls as exchanging after all steps)
            exchanges = tuple(plan[name] for name in order if plan[name] is not None)
            stepping = tuple((instances[name], funcs[name][2], instances[name].fmu.component,
                              ((plan[name],) if plan[name] is not None else ()) if seidel else
                              (exchanges if j == len(order) - 1 else ()))
                             for j, name in enumerate(order))
            h, exchange, record = self.step, self._exchange, self._record
            for k in _progress(range(n_steps), n_steps, progress, "co-simulation"):
                t = start_time + k * h
                if driver is not None:  # set inputs: the commands at t
                    drive(driver(t), t)
                for inst, do_step, component, after in stepping:  # step and exchange
                    status = do_step(component, t, h, 1)
                    if status > _WARNING:
                        raise _failure(inst, "doStep", status, t)
                    for entry in after:
                        exchange(entry, t)
                record(rec, k + 1, start_time + (k + 1) * h)
        finally:
            for inst in instances.values():
                inst.close()
        names = ["time"] + [f"{i}.{v}" for i, v in self.record]
        out = np.empty(n_steps + 1, dtype=[(n, "f8") for n in names])
        out["time"] = start_time + np.arange(n_steps + 1) * self.step  # t = t0 + k h, as in the loop
        for block, cols in blocks:
            for j, col in enumerate(cols):
                out[names[col]] = block[:, j]
        return out

    @staticmethod
    def _call(inst, function, **kwargs):
        from fmpy.fmi1 import FMICallException

        try:
            getattr(inst.fmu, function)(**kwargs)
        except FMICallException as err:
            raise _failure(inst, function, err.status, kwargs.get("currentCommunicationPoint")) from None

    @staticmethod
    def _set(inst, values, t=None):
        """``inst.set(values)``, a failed call reported as :class:`CoSimulationError`."""
        from fmpy.fmi1 import FMICallException

        try:
            inst.set(values)
        except FMICallException as err:
            function = err.function[4].lower() + err.function[5:]  # fmi2SetReal -> setReal
            raise _failure(inst, function, err.status, t) from None

    def _plan(self, instances, funcs, name, keep):
        """What to copy after stepping ``name``: its connected outputs (one getReal into a buffer) to each
        target (one setReal per target, from that buffer or from a gathered copy). None: no outputs."""
        conns = [c for c in self.connections if c.source == name]
        if not conns:
            return None
        source = instances[name]
        values = np.empty(len(conns))
        keep.append(values)
        groups = {}
        for idx, c in enumerate(conns):
            refs, idxs = groups.setdefault(c.target, ([], []))
            refs.append(instances[c.target].vr(c.input))
            idxs.append(idx)
        sets = []
        for target, (refs, idxs) in groups.items():
            if idxs == list(range(idxs[0], idxs[0] + len(idxs))):  # a run of the source's outputs: no copy
                address, gather = values.ctypes.data + idxs[0] * _DOUBLE, None
            else:
                picked = np.empty(len(idxs))
                keep.append(picked)
                address, gather = picked.ctypes.data, (np.array(idxs, dtype=np.intp), picked)
            sets.append((instances[target], funcs[target][1], instances[target].fmu.component,
                         _vr_array(refs, keep), len(refs), address, gather))
        return (source, funcs[name][0], source.fmu.component,
                _vr_array([source.vr(c.output) for c in conns], keep), len(conns), values, values.ctypes.data,
                tuple(sets))

    @staticmethod
    def _exchange(entry, t):
        if entry is None:
            return
        source, get, component, vrs, n, values, address, sets = entry
        status = get(component, vrs, n, address)
        if status > _WARNING:
            raise _failure(source, "getReal", status, t)
        for target, set_real, target_component, target_vrs, target_n, address, gather in sets:
            if gather is not None:
                np.take(values, gather[0], out=gather[1])
            status = set_real(target_component, target_vrs, target_n, address)
            if status > _WARNING:
                raise _failure(target, "setReal", status, t)

    @staticmethod
    def _record(rec, row, t):
        for inst, get, component, vrs, n, base, stride in rec:
            status = get(component, vrs, n, base + row * stride)
            if status > _WARNING:
                raise _failure(inst, "getReal", status, t)

    def _driver(self, instances, funcs, keep):
        """``drive(commands, t)``: sets the driver's commands. For each set of (instance, input) keys a plan
        is made once: all Real inputs -> one buffer filled per call and one setReal per instance; else the
        commands go through :meth:`Instance.set` (Integer, Boolean, and the errors of unknown names).
        Real commands equal to those set at the last call are not set again when no connection writes to
        any of those inputs (the FMU still holds them: a constant command costs no setReal per step)."""
        plans = {}
        connected = {(c.target, c.input) for c in self.connections}
        last_set = [None]  # the plan whose values the FMUs hold (None: unknown, or another path set inputs)

        def drive(commands, t):
            if not commands:
                return
            key = tuple(commands)
            plan = plans.get(key, False)
            if plan is False:
                if len(plans) >= 256:  # a driver with ever new key sets: keep the cache small
                    plans.clear()
                plan = self._driver_plan(instances, funcs, key, keep)
                # [perm, buffer, groups, the values set last or None, whether the FMUs hold them]
                plan = plans[key] = None if plan is None else [*plan, None, not connected.intersection(key)]
            if plan is None:
                last_set[0] = None
                self._drive(instances, commands, t)
                return
            perm, buffer, groups, last, held = plan
            values = [float(v) for v in commands.values()]
            if plan is last_set[0] and values == last:
                return
            last_set[0] = None
            buffer[:] = values if perm is None else [values[j] for j in perm]
            for inst, set_real, component, vrs, n, address in groups:
                status = set_real(component, vrs, n, address)
                if status > _WARNING:
                    raise _failure(inst, "setReal", status, t)
            if held:
                plan[3], last_set[0] = values, plan

        return drive

    @staticmethod
    def _driver_plan(instances, funcs, key, keep):
        """(permutation or None, buffer, ((instance, fmi2SetReal, component, refs, n, address), ...)) for
        the command keys ``key``, grouped by instance in order of first appearance; None if any key is not
        a Real variable of an instance."""
        by_inst = {}
        try:
            for j, (inst_name, var) in enumerate(key):
                inst = instances.get(inst_name)
                if inst is None or var not in inst.vars or inst.vars[var].type != "Real":
                    return None
                by_inst.setdefault(inst_name, []).append(j)
        except (TypeError, ValueError):  # not (instance, variable) pairs: reported by the general path
            return None
        perm = [j for js in by_inst.values() for j in js]
        buffer = (c_double * len(key))()
        keep.append(buffer)
        groups, offset = [], 0
        for inst_name, js in by_inst.items():
            inst = instances[inst_name]
            groups.append((inst, funcs[inst_name][1], inst.fmu.component,
                           _vr_array([inst.vr(key[j][1]) for j in js], keep), len(js),
                           addressof(buffer) + offset * _DOUBLE))
            offset += len(js)
        return (None if perm == list(range(len(key))) else perm), buffer, tuple(groups)

    @classmethod
    def _drive(cls, instances, commands, t=None):
        by_inst = {}
        for (inst_name, var), value in commands.items():
            by_inst.setdefault(inst_name, {})[var] = value
        for inst_name, values in by_inst.items():
            cls._set(instances[inst_name], values, t)


def _vr_array(refs, keep):
    """The address of a new fmi2ValueReference array of ``refs`` (kept alive in ``keep``)."""
    array = (c_uint * len(refs))(*refs)
    keep.append(array)
    return addressof(array)


def _failure(inst, function, status, t=None):
    """The CoSimulationError of a failed FMI call: the instance, the call, its status and the FMU's message."""
    label = _STATUS.get(status, str(status))
    when = f" at t = {t:g} s" if t is not None else ""
    return CoSimulationError(f"{inst.name}: {function}{when} returned {label}: {inst.last_message()}")


def write_csv(result, path):
    """Write a structured result array as CSV (header = field names)."""
    names = result.dtype.names
    columns = [result[n].astype(float).tolist() for n in names]  # Python floats, written as repr(x)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        w.writerows(zip(*columns))
