"""The general master `cosim` runs FMUs nobody in this project wrote: the Modelica
Association's Reference FMUs (FMI 2.0 builds), each alone as instance `m` for its
DefaultExperiment, and reproduces their reference results and FMPy's.

The fixtures are read from <repo root>/../shared/reference-fmus/ (CI has them at the
same place); a missing file FAILS the test with the path where it was expected.

For each of BouncingBall, Dahlquist, Feedthrough, Stair and VanDerPol:

1. `cosim run SCENARIO --csv FILE` exits 0.
2. Its CSV matches `reference/<Model>_out.csv` at every row: the same number of rows,
   and every output the FMI 2 build has (the reference is written for the FMI 3
   names, which are more) is compared.
3. FMPy's `simulate_fmu` (CoSimulation, the same start and stop, output_interval =
   step) gives the same rows as cosim. FMPy 0.3.32 does not record String variables
   of an FMI 2 FMU, so Feedthrough's String_output is compared with the reference
   only.
4. Stair ends itself (fmi2Discard with fmi2Terminated, last successful time 9 s):
   cosim ends the run normally at t = 9 s with counter = 10, as FMPy does, and says
   so on its `ended:` line.
5. None of the cart-pendulum summary lines (fell, settling time, max |z|, max |u|)
   are printed for these FMUs.

Tolerances: values are compared for EXACT equality (a Real parsed from its text and
compared with ==, an Integer or Enumeration as an int, a Boolean as the text
true/false, a String as text), times to within 1e-12 s. The models are
deterministic (fixed-step solvers inside the FMUs, no randomness, no wall clock), and
every master here hands them the same communication points and step sizes, so the
same values must come out bit for bit. Only time is allowed a difference: the
reference and FMPy write accumulated or multiplied sums such as 0.30000000000000004,
cosim writes exact decimals such as 0.3.
"""

from __future__ import annotations

import csv
import json
import re
from dataclasses import dataclass
from pathlib import Path

import pytest
from fmpy import read_model_description, simulate_fmu

from fmu_support import REPO_ROOT, run_cosim

REFERENCE_FMUS = REPO_ROOT.parent / "shared" / "reference-fmus"
FMI2_DIR = REFERENCE_FMUS / "fmi2"
REFERENCE_DIR = REFERENCE_FMUS / "reference"
MODELS = ("BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol")
INSTANCE = "m"
TIME_TOLERANCE = 1e-12
PENDULUM_LINES = ("fell:", "settling time:", "max |z|:", "max |u|:")


def require_fixture(path: Path) -> Path:
    """Fail (never skip) when a Reference FMU file is missing."""
    if not path.is_file():
        pytest.fail(
            f"{path} does not exist: the Modelica Reference FMUs are expected in {REFERENCE_FMUS} "
            f"(<repo root>/../shared/reference-fmus/, beside the repository {REPO_ROOT})",
            pytrace=False,
        )
    return path


def fmu_path(model: str) -> Path:
    return require_fixture(FMI2_DIR / f"{model}.fmu")


# ----------------------------------------------------------------- CSV values
def parse_value(text: str, type_: str, where: str):
    """A CSV cell as the value it is compared by: float, int, or text."""
    if type_ == "Real":
        try:
            return float(text)
        except ValueError:
            raise AssertionError(f"{where}: {text!r} is not a Real") from None
    if type_ in ("Integer", "Enumeration"):
        assert re.fullmatch(r"[+-]?[0-9]+", text), f"{where}: {text!r} is not an {type_}"
        return int(text)
    if type_ == "Boolean":
        assert text in ("true", "false"), f"{where}: {text!r} is not the text true or false"
        return text
    if type_ == "String":
        return text
    raise AssertionError(f"{where}: unexpected variable type {type_}")


def fmpy_value(value, type_: str):
    """An FMPy result value as the value it is compared by."""
    if type_ == "Real":
        return float(value)
    if type_ in ("Integer", "Enumeration"):
        return int(value)
    if type_ == "Boolean":
        return "true" if bool(value) else "false"
    raise AssertionError(f"FMPy recorded a variable of type {type_}")


def read_csv_file(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows, f"{path} is empty"
    header, body = rows[0], rows[1:]
    for k, row in enumerate(body):
        assert len(row) == len(header), f"{path} row {k}: {len(row)} cells for {len(header)} columns"
    return header, body


def assert_time_close(actual: float, expected: float, where: str) -> None:
    assert abs(actual - expected) <= TIME_TOLERANCE, (
        f"{where}: time {actual!r}, expected {expected!r} (within {TIME_TOLERANCE} s)"
    )


# ------------------------------------------------------------ model + reference
@dataclass(frozen=True)
class Experiment:
    start: float
    stop: float
    step: float


@dataclass
class Model:
    name: str
    path: Path
    outputs: dict[str, str]  # name -> FMI 2 type, in modelDescription order
    variables: list[str]  # every input and output
    experiment: Experiment
    reference_times: list[float]
    reference: dict[str, list]  # output name -> the reference's parsed values


def load_model(name: str) -> Model:
    path = fmu_path(name)
    md = read_model_description(str(path))
    assert md.fmiVersion == "2.0", f"{path}: fmiVersion {md.fmiVersion}, expected 2.0"
    assert md.coSimulation is not None, f"{path} has no Co-Simulation interface"
    outputs = {v.name: v.type for v in md.modelVariables if v.causality == "output"}
    assert outputs, f"{path} has no outputs"
    variables = [v.name for v in md.modelVariables if v.causality in ("input", "output")]

    ref_path = require_fixture(REFERENCE_DIR / f"{name}_out.csv")
    header, body = read_csv_file(ref_path)
    assert header[0] == "time", f"{ref_path}: first column {header[0]!r}, expected time"
    assert len(body) >= 2, f"{ref_path}: {len(body)} rows"
    missing = [n for n in outputs if n not in header]
    assert not missing, f"{ref_path} has no column for the FMI 2 outputs {missing}; columns: {header}"
    times = [float(row[0]) for row in body]
    reference = {
        n: [parse_value(row[header.index(n)], t, f"{ref_path} row {k} {n}") for k, row in enumerate(body)]
        for n, t in outputs.items()
    }

    de = md.defaultExperiment
    assert de is not None and de.stopTime is not None, f"{path}: no DefaultExperiment stopTime"
    start = float(de.startTime) if de.startTime is not None else 0.0
    # Feedthrough's DefaultExperiment has no stepSize: its reference's step is the one.
    step = float(de.stepSize) if de.stepSize is not None else times[1] - times[0]
    assert step > 0, f"{name}: step {step}"
    return Model(name, path, outputs, variables, Experiment(start, float(de.stopTime), step), times, reference)


# ------------------------------------------------------------------ the runs
@dataclass
class CosimRun:
    proc: object
    csv_path: Path
    times: list[float]
    columns: dict[str, list]  # output name -> parsed values
    header: list[str]


def scenario_text(model: Model) -> str:
    e = model.experiment
    return (
        f"# {model.name}, a Modelica Reference FMU, alone for its DefaultExperiment.\n"
        f"start_time = {e.start!r}\n"
        f"step = {e.step!r}\n"
        f"stop_time = {e.stop!r}\n"
        f"\n[fmus.{INSTANCE}]\n"
        f"path = {json.dumps(str(model.path))}\n"
    )


def cosim(model: Model, out_dir: Path) -> CosimRun:
    scenario = out_dir / f"{model.name}.toml"
    scenario.write_text(scenario_text(model))
    mcap_path = out_dir / f"{model.name}.mcap"
    csv_path = out_dir / f"{model.name}.csv"
    proc = run_cosim(["run", str(scenario), "--out", str(mcap_path), "--csv", str(csv_path)])
    assert proc.returncode == 0, (
        f"cosim run {scenario} exited {proc.returncode}\nscenario:\n{scenario.read_text()}\n"
        f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr[-4000:]}"
    )
    assert csv_path.is_file(), f"cosim did not write {csv_path}\nstdout:\n{proc.stdout}"
    header, body = read_csv_file(csv_path)
    assert header[0] == "time", f"{csv_path}: first column {header[0]!r}, expected time"
    expected = {f"{INSTANCE}.{n}" for n in model.variables}
    assert set(header[1:]) == expected and len(header) == len(expected) + 1, (
        f"{csv_path}: columns {header[1:]}, expected every input and output: {sorted(expected)}"
    )
    columns = {
        n: [parse_value(row[header.index(f"{INSTANCE}.{n}")], t, f"{csv_path} row {k} {n}") for k, row in enumerate(body)]
        for n, t in model.outputs.items()
    }
    return CosimRun(proc, csv_path, [float(row[0]) for row in body], columns, header)


@pytest.fixture(scope="module")
def models():
    """model name -> Model, each read once per module (inside the test that asks)."""
    cache: dict[str, Model] = {}

    def get(name: str) -> Model:
        if name not in cache:
            cache[name] = load_model(name)
        return cache[name]

    return get


@pytest.fixture(scope="module")
def cosim_run(models, tmp_path_factory):
    """model name -> CosimRun, each FMU run through cosim once per module."""
    out_dir = tmp_path_factory.mktemp("reference-fmus")
    cache: dict[str, CosimRun] = {}

    def get(name: str) -> CosimRun:
        if name not in cache:
            cache[name] = cosim(models(name), out_dir)
        return cache[name]

    return get


@pytest.fixture(scope="module")
def fmpy_run(models):
    """model name -> FMPy's simulate_fmu result, once per module."""
    cache = {}

    def get(name: str):
        if name not in cache:
            model = models(name)
            e = model.experiment
            cache[name] = simulate_fmu(
                str(model.path),
                fmi_type="CoSimulation",
                start_time=e.start,
                stop_time=e.stop,
                output_interval=e.step,
            )
        return cache[name]

    return get


# ------------------------------------------------------------------- tests
@pytest.mark.parametrize("model", MODELS)
def test_cosim_runs_the_reference_fmu(cosim_run, model):
    run = cosim_run(model)
    assert run.proc.returncode == 0
    assert len(run.times) >= 2, f"{run.csv_path}: {len(run.times)} rows"


@pytest.mark.parametrize("model", MODELS)
def test_cosim_reproduces_the_reference_result(models, cosim_run, model):
    m = models(model)
    run = cosim_run(model)
    assert len(run.times) == len(m.reference_times), (
        f"{model}: cosim wrote {len(run.times)} rows (t = {run.times[0]} .. {run.times[-1]}), "
        f"the reference has {len(m.reference_times)} (t = {m.reference_times[0]} .. {m.reference_times[-1]})"
    )
    for k, (t, t_ref) in enumerate(zip(run.times, m.reference_times)):
        assert_time_close(t, t_ref, f"{model} row {k}")
    for name in m.outputs:
        got, want = run.columns[name], m.reference[name]
        for k in range(len(want)):
            assert got[k] == want[k], (
                f"{model}.{name} at row {k} (t = {run.times[k]}): cosim {got[k]!r}, reference {want[k]!r}"
            )


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_agrees_with_cosim(models, cosim_run, fmpy_run, model):
    m = models(model)
    run = cosim_run(model)
    result = fmpy_run(model)
    recorded = [n for n in result.dtype.names if n != "time"]
    # Every output FMPy can record (it records no FMI 2 String) is in its result.
    assert set(recorded) == {n for n, t in m.outputs.items() if t != "String"}, (
        f"{model}: FMPy recorded {recorded}, outputs {m.outputs}"
    )
    assert len(result) == len(run.times), (
        f"{model}: FMPy gave {len(result)} rows (t = {result['time'][0]} .. {result['time'][-1]}), "
        f"cosim {len(run.times)} (t = {run.times[0]} .. {run.times[-1]})"
    )
    for k, t in enumerate(run.times):
        assert_time_close(t, float(result["time"][k]), f"{model} row {k} (cosim vs FMPy)")
    for name in recorded:
        type_ = m.outputs[name]
        for k in range(len(result)):
            want = fmpy_value(result[name][k], type_)
            got = run.columns[name][k]
            assert got == want, f"{model}.{name} at row {k} (t = {run.times[k]}): cosim {got!r}, FMPy {want!r}"


def test_stair_ends_itself_at_9_s(cosim_run, fmpy_run):
    run = cosim_run("Stair")
    assert_time_close(run.times[-1], 9.0, "Stair: cosim's last row")
    assert run.times[-1] < 10.0 - 0.1, f"Stair: cosim went on to t = {run.times[-1]}"
    assert run.columns["counter"][-1] == 10, f"Stair: cosim's last counter {run.columns['counter'][-1]}"
    result = fmpy_run("Stair")
    assert_time_close(float(result["time"][-1]), 9.0, "Stair: FMPy's last row")
    assert int(result["counter"][-1]) == 10, f"Stair: FMPy's last counter {result['counter'][-1]}"
    ended = [line for line in run.proc.stdout.splitlines() if line.startswith("ended:")]
    assert len(ended) == 1, f"Stair: expected one `ended:` line in cosim's stdout:\n{run.proc.stdout}"
    line = ended[0]
    assert re.search(rf"(?<![\w.]){re.escape(INSTANCE)}(?![\w.])", line.removeprefix("ended:")), (
        f"Stair: the `ended:` line does not name the instance `{INSTANCE}`: {line!r}"
    )
    assert "fmi2Terminated" in line, f"Stair: the `ended:` line does not say fmi2Terminated: {line!r}"


@pytest.mark.parametrize("model", MODELS)
def test_no_pendulum_summary_for_a_foreign_fmu(cosim_run, model):
    stdout = cosim_run(model).proc.stdout
    for label in PENDULUM_LINES:
        assert label not in stdout, f"{model}: cosim printed the cart-pendulum line {label!r}:\n{stdout}"
