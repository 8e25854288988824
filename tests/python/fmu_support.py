"""Helpers shared by the Python tests: locating and loading the packaged FMUs with
FMPy, a capturing logger callback, name-based get/set, and the cosim master."""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Error,
    fmi2OK,
)
from fmpy import calloc, free
from fmpy.logging import addLoggerProxy

REPO_ROOT = Path(__file__).resolve().parents[2]
FMU_DIR = REPO_ROOT / "target" / "fmu"
PLANT_FMU = FMU_DIR / "InvertedPendulum.fmu"
CONTROLLER_FMU = FMU_DIR / "NonlinearController.fmu"

STEP = 0.02
N_STEPS = 500  # 10 s at 20 ms
STEP_NS = 20_000_000


def require_file(path: Path) -> Path:
    """Fail (never skip) when a packaged FMU is missing."""
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: run `cargo xtask fmus` in {REPO_ROOT} to build and package the FMUs",
            pytrace=False,
        )
    return path


def venv_tool(name: str) -> str:
    """A console script installed beside the running interpreter (the test venv)."""
    candidate = Path(sys.executable).parent / name
    if candidate.exists():
        return str(candidate)
    found = shutil.which(name)
    if found is None:
        pytest.fail(f"`{name}` is not installed: pip install -r tests/python/requirements.txt", pytrace=False)
    return found


# ----------------------------------------------------------------- logger capture
@dataclass
class LogMessage:
    instance: str
    status: int
    category: str
    message: str

    def __str__(self) -> str:
        return f"[{self.instance}] status={self.status} category={self.category}: {self.message}"


LOG: list[LogMessage] = []


def _log_callback(_env, instance_name, status, category, message):
    def dec(b):
        return b.decode("utf-8", "replace") if b is not None else ""

    LOG.append(LogMessage(dec(instance_name), int(status), dec(category), dec(message)))


# Keep the ctypes objects alive for the whole process. FMPy's native logger proxy
# formats the printf-style message (and its variadic arguments) and forwards it to
# the Python function registered last, process-wide.
_LOGGER = fmi2CallbackLoggerTYPE(_log_callback)
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = _LOGGER
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(ctypes.byref(CALLBACKS))


def messages_of(instance: str) -> list[LogMessage]:
    return [m for m in LOG if m.instance == instance]


# ------------------------------------------------------------------- FMU wrapper
class Fmu:
    """One packaged FMU: its model description and an extracted copy."""

    def __init__(self, path: Path, unzipdir: Path):
        self.path = require_file(Path(path))
        self.md = read_model_description(str(self.path))
        self.unzipdir = str(extract(str(self.path), str(unzipdir)))
        self.identifier = self.md.coSimulation.modelIdentifier
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._counter = 0

    def var(self, name: str):
        return self.vars[name]

    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def names(self, *causalities: str) -> list[str]:
        return [v.name for v in self.md.modelVariables if v.causality in causalities]

    def fresh_name(self, prefix: str) -> str:
        self._counter += 1
        return f"{prefix}_{os.getpid()}_{self._counter}"

    def slave(
        self,
        instance_name: str | None = None,
        guid: str | None = None,
        logging_on: bool = True,
        model_exchange: bool = False,
    ) -> "Slave":
        """Load the library, instantiate with the capturing logger, state `instantiated`.
        With model_exchange, the instance is FMPy's FMU2Model (fmuType ModelExchange)."""
        name = instance_name or self.fresh_name(self.identifier)
        raw = (FMU2Model if model_exchange else FMU2Slave)(
            guid=self.md.guid if guid is None else guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.identifier,
            instanceName=name,
        )
        try:
            raw.instantiate(callbacks=CALLBACKS, loggingOn=logging_on)
        except Exception:
            raw.freeLibrary()
            raise
        return Slave(self, raw, name)


class Slave:
    """An instantiated FMU2Slave (or FMU2Model) with name-based access."""

    def __init__(self, fmu: Fmu, raw: FMU2Slave, name: str):
        self.fmu = fmu
        self.raw = raw
        self.name = name
        self.freed = False

    def set(self, **values) -> None:
        for name, value in values.items():
            v = self.fmu.var(name)
            if v.type == "Real":
                self.raw.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.raw.setInteger([v.valueReference], [int(value)])
            elif v.type == "Boolean":
                self.raw.setBoolean([v.valueReference], [bool(value)])
            else:
                raise TypeError(f"{name}: unsupported type {v.type}")

    def get(self, name: str):
        v = self.fmu.var(name)
        if v.type == "Real":
            return self.raw.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.raw.getInteger([v.valueReference])[0]
        if v.type == "Boolean":
            return self.raw.getBoolean([v.valueReference])[0]
        raise TypeError(f"{name}: unsupported type {v.type}")

    def get_many(self, names) -> dict:
        return {n: self.get(n) for n in names}

    def initialize(self, **start) -> "Slave":
        """setupExperiment, start values, enter and exit initialization mode."""
        self.raw.setupExperiment(startTime=0.0)
        self.set(**start)
        self.raw.enterInitializationMode()
        self.raw.exitInitializationMode()
        return self

    def do_step(self, k: int, h: float = STEP) -> None:
        self.raw.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)

    def free(self) -> None:
        """fmi2FreeInstance, then unload the library (FMPy's freeInstance)."""
        if not self.freed:
            self.freed = True
            self.raw.freeInstance()

    def terminate_and_free(self) -> None:
        """Terminate (its status is not the point here) and free."""
        if self.freed:
            return
        try:
            self.raw.terminate()
        except FMICallException:
            pass
        finally:
            self.free()


def start_value(v):
    """A variable's declared start value as a Python value of its type."""
    if v.type == "Real":
        return float(v.start)
    if v.type == "Integer":
        return int(v.start)
    if v.type == "Boolean":
        return v.start in ("true", "1", True)
    raise TypeError(f"{v.name}: unsupported type {v.type}")


# --------------------------------------------------------------- exchange loops
PLANT_RECORDED = ("u", "theta", "theta_dot", "z", "z_dot", "theta_enc", "z_enc")
CONTROLLER_RECORDED = ("theta", "z", "u", "theta_dot_est", "z_dot_est")


def fmpy_closed_loop(plant_fmu: Fmu, ctrl_fmu: Fmu, plant_start: dict, ctrl_start: dict, n_steps: int = N_STEPS):
    """A master in Python with the harness's exchange order. At each t_k: read
    plant.theta and plant.z, set them on the controller, read controller.u, set it
    on the plant, record every input and output of both, then doStep both (no step
    after the last record). Returns two lists of per-k dicts."""
    plant = plant_fmu.slave().initialize(**plant_start)
    ctrl = ctrl_fmu.slave().initialize(**ctrl_start)
    plant_names = plant_fmu.names("input", "output")
    ctrl_names = ctrl_fmu.names("input", "output")
    plant_rec, ctrl_rec = [], []
    try:
        for k in range(n_steps + 1):
            theta = plant.get("theta")
            z = plant.get("z")
            ctrl.set(theta=theta, z=z)
            u = ctrl.get("u")
            plant.set(u=u)
            plant_rec.append(plant.get_many(plant_names))
            ctrl_rec.append(ctrl.get_many(ctrl_names))
            if k == n_steps:
                break
            plant.do_step(k)
            ctrl.do_step(k)
    finally:
        plant.terminate_and_free()
        ctrl.terminate_and_free()
    return plant_rec, ctrl_rec


def expect_fmi_error(fn, *args, **kwargs) -> FMICallException:
    """Call an FMPy wrapper and require it to raise with status fmi2Error."""
    with pytest.raises(FMICallException) as info:
        fn(*args, **kwargs)
    assert info.value.status == fmi2Error, f"{info.value.function} returned status {info.value.status}, expected fmi2Error (3)"
    return info.value


def assert_logged(instance: str, since: int, *keywords: str) -> LogMessage:
    """Require a message with a non-OK status (so not a call trace) for `instance`,
    logged after LOG[since], that contains one of the keywords as a whole word or
    phrase (case-insensitive)."""
    new = [m for m in LOG[since:] if m.instance == instance and m.status != fmi2OK]
    patterns = [re.compile(r"(?<![A-Za-z0-9_])" + re.escape(k) + r"(?![A-Za-z0-9_])", re.IGNORECASE) for k in keywords]
    for m in new:
        if any(p.search(m.message) for p in patterns):
            return m
    listing = "\n".join(str(m) for m in LOG[since:] if m.instance == instance) or "(nothing logged)"
    raise AssertionError(f"no error message naming the problem (any of {keywords}) for {instance}; got:\n{listing}")


# -------------------------------------------------------------------- the master
def run_cosim(args: list[str], timeout: float = 3600.0) -> subprocess.CompletedProcess:
    """`cargo run --release -q -p cosim -- ARGS` in the repository root."""
    cmd = ["cargo", "run", "--release", "-q", "-p", "cosim", "--", *args]
    return subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True, timeout=timeout)


__all__ = [
    "CONTROLLER_FMU",
    "CONTROLLER_RECORDED",
    "Fmu",
    "LOG",
    "N_STEPS",
    "PLANT_FMU",
    "PLANT_RECORDED",
    "REPO_ROOT",
    "STEP",
    "STEP_NS",
    "Slave",
    "assert_logged",
    "expect_fmi_error",
    "fmi2Error",
    "fmi2OK",
    "fmpy_closed_loop",
    "messages_of",
    "require_file",
    "run_cosim",
    "venv_tool",
]


def run_check(*args: str, timeout: float = 600.0) -> subprocess.CompletedProcess:
    """Run `subprocess_checks.py ARGS` in a fresh interpreter, so that a crash is a
    failing exit code instead of a dead test run."""
    script = Path(__file__).with_name("subprocess_checks.py")
    return subprocess.run([sys.executable, str(script), *args], capture_output=True, text=True, timeout=timeout)
