"""The FMI 3.0 builds of both FMUs: clean in both FMI 3 checkers, and the same numbers
as the FMI 2.0 builds, bit for bit, open loop and closed loop, with FMPy's own FMI 3.0
master (FMU3Slave) driving them."""

import re
import shutil
import subprocess
import zipfile
from ctypes import c_double

import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Model, FMU3Slave

from fmu_support import CONTROLLER_FMU, FMU_DIR, PLANT_FMU, STEP, fmpy_closed_loop, require_file, venv_tool

PLANT3 = FMU_DIR / "fmi3" / "InvertedPendulum.fmu"
CONTROLLER3 = FMU_DIR / "fmi3" / "NonlinearController.fmu"
FMUS3 = [pytest.param(PLANT3, id="InvertedPendulum"), pytest.param(CONTROLLER3, id="NonlinearController")]
N_STEPS = 250


def run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return proc, proc.stdout + proc.stderr


@pytest.mark.parametrize("path", FMUS3)
def test_fmpy_validate_is_clean(path):
    require_file(path)
    proc, out = run([venv_tool("fmpy"), "validate", str(path)])
    assert proc.returncode == 0, out
    assert "No problems found." in out, out


@pytest.mark.parametrize("path", FMUS3)
def test_fmutool_check_is_clean(path):
    require_file(path)
    proc, out = run([venv_tool("fmutool"), "-input", str(path), "-check"])
    assert proc.returncode == 0, out
    bad = [line for line in out.splitlines() if re.match(r"\s*(ERROR|WARNING|FATAL|CRITICAL)\b", line, re.IGNORECASE)]
    assert not bad, "fmutool reported:\n" + "\n".join(bad)
    assert "compliant with FMI-3.0" in out, out
    assert "No semantic error against the FMI-3 standard" in out, out


@pytest.mark.parametrize("fmi2, fmi3", [(PLANT_FMU, PLANT3), (CONTROLLER_FMU, CONTROLLER3)], ids=["InvertedPendulum", "NonlinearController"])
def test_same_table_in_both_standards(fmi2, fmi3):
    md2 = read_model_description(str(require_file(fmi2)))
    md3 = read_model_description(str(require_file(fmi3)))
    assert md3.fmiVersion == "3.0"
    assert md3.instantiationToken == md2.guid, "the FMI 3.0 token is the table's GUID"
    by_name3 = {v.name: v for v in md3.modelVariables}
    assert by_name3.pop("time").causality == "independent"
    types = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
    assert sorted(by_name3) == sorted(v.name for v in md2.modelVariables)
    for v2 in md2.modelVariables:
        v3 = by_name3[v2.name]
        assert (v3.type, v3.causality, v3.variability, v3.start, v3.unit, v3.valueReference) == (
            types[v2.type], v2.causality, v2.variability, v2.start, v2.unit, v2.valueReference
        ), v2.name
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]
    assert [u.variable.name for u in md3.derivatives] == [u.variable.name for u in md2.derivatives]
    for a, b in zip(md3.outputs, md2.outputs):
        assert sorted(d.name for d in a.dependencies) == sorted(d.name for d in b.dependencies)
    with zipfile.ZipFile(fmi3) as z:
        binaries = [n for n in z.namelist() if n.startswith("binaries/")]
    assert binaries == [f"binaries/x86_64-linux/{md3.coSimulation.modelIdentifier}.so"], binaries


def test_each_binary_exports_only_its_own_standard(tmp_path):
    nm = shutil.which("nm")
    assert nm, "nm (binutils) is needed to list the exported symbols"
    for fmi3, fmi2 in ((PLANT3, PLANT_FMU), (CONTROLLER3, CONTROLLER_FMU)):
        for path, prefix, count in ((fmi3, "fmi3", 75), (fmi2, "fmi2", 44)):
            with zipfile.ZipFile(require_file(path)) as z:
                so = next(n for n in z.namelist() if n.endswith(".so"))
                target = tmp_path / f"{prefix}-{path.stem}.so"
                target.write_bytes(z.read(so))
            out = subprocess.run([nm, "-D", "--defined-only", str(target)], capture_output=True, text=True, check=True).stdout
            symbols = [line.split()[-1] for line in out.splitlines() if " T " in line]
            assert len(symbols) == count and all(s.startswith(prefix) for s in symbols), (path, symbols)


def test_plant_open_loop_is_bit_identical_to_fmi2():
    args = dict(stop_time=2.0, output_interval=STEP, start_values={"theta0": 0.1, "u": 0.5})
    r2 = simulate_fmu(str(require_file(PLANT_FMU)), fmi_type="CoSimulation", **args)
    r3 = simulate_fmu(str(require_file(PLANT3)), fmi_type="CoSimulation", **args)
    assert r2.dtype.names == r3.dtype.names
    assert len(r2) == len(r3) == 101
    for name in r2.dtype.names:
        assert (r2[name] == r3[name]).all(), name


def test_plant_model_exchange_runs_in_fmpy():
    """FMPy's own solver on the FMI 3.0 Model Exchange interface stays close to the
    Co-Simulation result (different integrators, so not bit-identical)."""
    args = dict(stop_time=1.0, output_interval=STEP, start_values={"theta0": 0.1}, output=["theta", "z"])
    cs = simulate_fmu(str(require_file(PLANT3)), fmi_type="CoSimulation", **args)
    me = simulate_fmu(str(require_file(PLANT3)), fmi_type="ModelExchange", **args)
    assert abs(cs["theta"][-1] - me["theta"][-1]) < 1e-3 * max(1.0, abs(cs["theta"][-1]))
    assert abs(cs["z"][-1] - me["z"][-1]) < 1e-3 * max(1.0, abs(cs["z"][-1]))


class Slave3:
    """An FMI 3.0 Co-Simulation instance driven by FMU3Slave, by variable name."""

    def __init__(self, path, unzipdir, name, start):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v for v in self.md.modelVariables}
        self.raw = FMU3Slave(
            guid=self.md.instantiationToken,
            unzipDirectory=extract(str(path), unzipdir=str(unzipdir)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.raw.instantiate()
        self.set(**start)
        self.raw.enterInitializationMode(startTime=0.0)
        self.raw.exitInitializationMode()

    def set(self, **values):
        for name, value in values.items():
            v = self.vr[name]
            setter = {"Float64": self.raw.setFloat64, "Int32": self.raw.setInt32, "Boolean": self.raw.setBoolean}[v.type]
            setter([v.valueReference], [value])

    def get(self, name):
        v = self.vr[name]
        getter = {"Float64": self.raw.getFloat64, "Int32": self.raw.getInt32, "Boolean": self.raw.getBoolean}[v.type]
        return getter([v.valueReference])[0]

    def names(self, *causalities):
        return [v.name for v in self.md.modelVariables if v.causality in causalities]

    def step(self, k):
        event, terminate, early, last = self.raw.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        assert (event, terminate, early) == (False, False, False)
        assert last == pytest.approx((k + 1) * STEP, abs=1e-12)

    def free(self):
        self.raw.terminate()
        self.raw.freeInstance()


def test_closed_loop_with_fmu3slave_is_bit_identical_to_fmi2(plant_fmu, controller_fmu, tmp_path):
    plant_start, ctrl_start = {"theta0": 0.2}, {}
    rec2_plant, rec2_ctrl = fmpy_closed_loop(plant_fmu, controller_fmu, plant_start, ctrl_start, N_STEPS)
    plant = Slave3(require_file(PLANT3), tmp_path / "p", "plant3", plant_start)
    ctrl = Slave3(require_file(CONTROLLER3), tmp_path / "c", "controller3", ctrl_start)
    try:
        for k in range(N_STEPS + 1):
            ctrl.set(theta=plant.get("theta"), z=plant.get("z"))
            plant.set(u=ctrl.get("u"))
            got_plant = {n: plant.get(n) for n in plant.names("input", "output")}
            got_ctrl = {n: ctrl.get(n) for n in ctrl.names("input", "output")}
            assert got_plant == rec2_plant[k], f"plant differs at k={k}"
            assert got_ctrl == rec2_ctrl[k], f"controller differs at k={k}"
            if k < N_STEPS:
                plant.step(k)
                ctrl.step(k)
    finally:
        plant.free()
        ctrl.free()
    assert abs(rec2_plant[-1]["theta"]) < 0.2, "the loop should be stabilizing"


def test_model_exchange_through_fmu3model(tmp_path):
    """The Model Exchange call sequence of FMI 3.0 by hand: Event Mode after
    initialization, fmi3UpdateDiscreteStates reports nothing, Continuous-Time Mode,
    derivatives match the state count."""
    md = read_model_description(str(require_file(PLANT3)))
    fmu = FMU3Model(
        guid=md.instantiationToken,
        unzipDirectory=extract(str(PLANT3), unzipdir=str(tmp_path)),
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="me3",
    )
    fmu.instantiate()
    theta0 = next(v for v in md.modelVariables if v.name == "theta0")
    fmu.setFloat64([theta0.valueReference], [0.1])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    assert fmu.updateDiscreteStates() == (False, False, False, False, False, 0.0)
    fmu.enterContinuousTimeMode()
    assert fmu.getNumberOfContinuousStates() == 4
    x = (c_double * 4)()
    dx = (c_double * 4)()
    fmu.getContinuousStates(x, 4)
    fmu.getContinuousStateDerivatives(dx, 4)
    assert list(x) == [0.1, 0.0, 0.0, 0.0], "the states are theta, theta_dot, z, z_dot"
    assert dx[0] == 0.0 and dx[1] > 0, "theta0 = 0.1 rad at rest: the pendulum starts to fall"
    fmu.terminate()
    fmu.freeInstance()


def test_fmu3slave_closed_loop_matches_cosim_with_the_fmi3_pair(tmp_path):
    """The default scenario through cosim with the FMI 3.0 pair, against FMPy's FMI 3.0
    master doing the same exchange: every input and output at every point, bit for bit."""
    import csv

    from fmu_support import run_cosim

    out = tmp_path / "run.csv"
    proc = run_cosim(["run", "scenarios/default-fmi3.toml", "--csv", str(out), "--out", str(tmp_path / "run.mcap")])
    assert proc.returncode == 0, proc.stderr
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 501
    plant = Slave3(require_file(PLANT3), tmp_path / "p", "plant", {"theta0": 1.0})
    ctrl = Slave3(require_file(CONTROLLER3), tmp_path / "c", "controller", {})
    try:
        for k, row in enumerate(rows):
            ctrl.set(theta=plant.get("theta"), z=plant.get("z"))
            plant.set(u=ctrl.get("u"))
            assert float(row["time"]) == pytest.approx(k * STEP, abs=1e-12)
            for prefix, slave in (("plant", plant), ("controller", ctrl)):
                for name in slave.names("input", "output"):
                    assert float(row[f"{prefix}.{name}"]) == slave.get(name), f"{prefix}.{name} at k={k}"
            if k < len(rows) - 1:
                plant.step(k)
                ctrl.step(k)
    finally:
        plant.free()
        ctrl.free()
