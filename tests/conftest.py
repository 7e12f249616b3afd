"""Shared fixtures: the built FMU (built into a temporary folder when build/ has none)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _fresh(fmu):
    """The FMU exists and is newer than every source file it is built from."""
    if not fmu.exists():
        return False
    sources = [*(ROOT / "fmu_src").rglob("*.py"), *(ROOT / "fmu_src").rglob("*.c"), ROOT / "build_fmu.py",
               ROOT / "build_native.py"]
    return fmu.stat().st_mtime >= max(p.stat().st_mtime for p in sources)


def _built(name, out):
    """``name``.fmu built and validated by build_fmu.py into ``out``, in a child process: the builder imports
    the slave, and with it the FMU's private copy of turntrac, which must not stay in this process (an
    instance would then run the build's copy instead of its own resources)."""
    done = subprocess.run([sys.executable, str(ROOT / "build_fmu.py"), "--out", str(out), "--no-ssp", name],
                          capture_output=True, text=True, cwd=str(ROOT))
    assert done.returncode == 0, done.stdout + done.stderr
    return out / f"{name}.fmu"


@pytest.fixture(scope="session")
def fmu_path(tmp_path_factory):
    """Path of TerrainTrack.fmu, built by build_fmu.py and valid."""
    fmu = ROOT / "build" / "TerrainTrack.fmu"
    return fmu if _fresh(fmu) else _built("TerrainTrack", tmp_path_factory.mktemp("build"))


@pytest.fixture(scope="session")
def vd_path(tmp_path_factory):
    """Path of VehicleDynamics.fmu, built by build_fmu.py and valid."""
    fmu = ROOT / "build" / "VehicleDynamics.fmu"
    return fmu if _fresh(fmu) else _built("VehicleDynamics", tmp_path_factory.mktemp("build_vd"))


class Slave:
    """A TerrainTrack instance driven through fmpy's FMU2Slave, set by variable name."""

    def __init__(self, path, **start):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.kind = {v.name: v.type for v in self.md.modelVariables}
        self.dir = extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="test")
        self.messages = []  # (status, message) logged by the FMU
        self.fmu.instantiate(callbacks=self._callbacks(), loggingOn=True)
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.set(**start)
        self.fmu.exitInitializationMode()

    def _callbacks(self):
        from ctypes import byref

        from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
        from fmpy.fmi1 import calloc, free
        from fmpy.logging import addLoggerProxy

        def logger(component, instance, status, category, message):
            self.messages.append((status, message.decode("utf-8", "replace")))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))
        self._cb = cb  # keep the ctypes callbacks alive as long as the instance
        return cb

    def set(self, **values):
        for name, value in values.items():
            if self.kind[name] == "Boolean":
                self.fmu.setBoolean([self.vr[name]], [bool(value)])
            elif self.kind[name] == "Integer":
                self.fmu.setInteger([self.vr[name]], [int(value)])
            else:
                self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, name):
        if self.kind[name] == "Boolean":
            return self.fmu.getBoolean([self.vr[name]])[0]
        return self.fmu.getReal([self.vr[name]])[0]

    def close(self):
        try:
            self.fmu.terminate()
            self.fmu.freeInstance()
        finally:
            shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture
def slave_factory(fmu_path):
    made = []

    def make(**start):
        s = Slave(fmu_path, **start)
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()
