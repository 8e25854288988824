"""The general master `cosim` runs FMUs nobody in this project wrote: the Modelica
Association's Reference FMUs (FMI 2.0 and FMI 3.0 builds), each alone as instance `m`
for its DefaultExperiment, and reproduces their reference results and FMPy's.

The FMI 3.0 builds (BouncingBall, Dahlquist, Feedthrough, Stair) go through the same
checks with their own types: Float32 is compared as float32, the integer types as
Python ints (Int64 and UInt64 exactly), Binary as its lowercase hex text. FMPy records
no String or Binary, so those are compared with the reference only; Feedthrough is
also run with start values at the edges of every type's range, against FMPy given the
same start values.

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

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from fmu_support import REPO_ROOT, run_cosim

REFERENCE_FMUS = REPO_ROOT.parent / "shared" / "reference-fmus"
FMI2_DIR = REFERENCE_FMUS / "fmi2"
FMI3_DIR = REFERENCE_FMUS / "fmi3"
FMI3_MODELS = ("BouncingBall", "Dahlquist", "Feedthrough", "Stair")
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


def fmu_path(model: str, fmi: str = "2") -> Path:
    return require_fixture((FMI2_DIR if fmi == "2" else FMI3_DIR) / f"{model}.fmu")


FMI3_INTEGERS = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")


# ----------------------------------------------------------------- CSV values
def parse_value(text: str, type_: str, where: str):
    """A CSV cell as the value it is compared by: float, int, or text."""
    if type_ in ("Real", "Float64"):
        try:
            return float(text)
        except ValueError:
            raise AssertionError(f"{where}: {text!r} is not a {type_}") from None
    if type_ == "Float32":
        try:
            return np.float32(text)
        except ValueError:
            raise AssertionError(f"{where}: {text!r} is not a Float32") from None
    if type_ == "Binary":
        assert re.fullmatch(r"([0-9a-f]{2})*", text), f"{where}: {text!r} is not lowercase hex bytes"
        return text
    if type_ in ("Integer", "Enumeration") + FMI3_INTEGERS:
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
    if type_ in ("Real", "Float64"):
        return float(value)
    if type_ == "Float32":
        return np.float32(value)
    if type_ in ("Integer", "Enumeration") + FMI3_INTEGERS:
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


def load_model(name: str, fmi: str = "2") -> Model:
    path = fmu_path(name, fmi)
    md = read_model_description(str(path))
    assert md.fmiVersion == f"{fmi}.0", f"{path}: fmiVersion {md.fmiVersion}, expected {fmi}.0"
    assert md.coSimulation is not None, f"{path} has no Co-Simulation interface"
    # FMPy lists an FMI 3 <Alias> as another variable with the same value reference;
    # cosim records each variable once, under its own name.
    seen: set[int] = set()
    own = []
    for v in md.modelVariables:
        if fmi == "3" and v.valueReference in seen:
            continue
        seen.add(v.valueReference)
        own.append(v)
    outputs = {v.name: v.type for v in own if v.causality == "output"}
    assert outputs, f"{path} has no outputs"
    variables = [v.name for v in own if v.causality in ("input", "output")]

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


def scenario_text(model: Model, start: str = "") -> str:
    e = model.experiment
    return (
        f"# {model.name}, a Modelica Reference FMU, alone for its DefaultExperiment.\n"
        f"start_time = {e.start!r}\n"
        f"step = {e.step!r}\n"
        f"stop_time = {e.stop!r}\n"
        f"\n[fmus.{INSTANCE}]\n"
        f"path = {json.dumps(str(model.path))}\n"
        + (f"start = {{ {start} }}\n" if start else "")
    )


def cosim(model: Model, out_dir: Path, tag: str = "", start: str = "") -> CosimRun:
    stem = f"{model.name}{tag}"
    scenario = out_dir / f"{stem}.toml"
    scenario.write_text(scenario_text(model, start))
    mcap_path = out_dir / f"{stem}.mcap"
    csv_path = out_dir / f"{stem}.csv"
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


def assert_reproduces_reference(m, run, where):
    """Every row time and every output value of `run` as in the reference CSV of `m`."""
    assert len(run.times) == len(m.reference_times), (
        f"{where}: cosim wrote {len(run.times)} rows (t = {run.times[0]} .. {run.times[-1]}), "
        f"the reference has {len(m.reference_times)} (t = {m.reference_times[0]} .. {m.reference_times[-1]})"
    )
    for k, (t, t_ref) in enumerate(zip(run.times, m.reference_times)):
        assert_time_close(t, t_ref, f"{where} row {k}")
    for name in m.outputs:
        got, want = run.columns[name], m.reference[name]
        for k in range(len(want)):
            assert got[k] == want[k], (
                f"{where}.{name} at row {k} (t = {run.times[k]}): cosim {got[k]!r}, reference {want[k]!r}"
            )


@pytest.mark.parametrize("model", MODELS)
def test_cosim_reproduces_the_reference_result(models, cosim_run, model):
    assert_reproduces_reference(models(model), cosim_run(model), model)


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


# ------------------------------------------------------------ FMI 3.0 builds
@pytest.fixture(scope="module")
def fmi3(tmp_path_factory):
    """model name -> (Model, CosimRun, FMPy result) of the FMI 3.0 build, once each."""
    out_dir = tmp_path_factory.mktemp("reference-fmus-3")
    cache = {}

    def get(name: str):
        if name not in cache:
            model = load_model(name, "3")
            e = model.experiment
            result = simulate_fmu(
                str(model.path),
                fmi_type="CoSimulation",
                start_time=e.start,
                stop_time=e.stop,
                output_interval=e.step,
            )
            cache[name] = (model, cosim(model, out_dir, tag="-fmi3"), result)
        return cache[name]

    return get


def assert_same_as_fmpy(model: Model, run: CosimRun, result, where: str) -> int:
    """Every output FMPy recorded equals cosim's at every row; returns how many."""
    # FMPy also records aliases (BouncingBall's h_ft); the variables themselves are
    # compared.
    recorded = [n for n in result.dtype.names if n in model.outputs]
    assert set(recorded) == {n for n, t in model.outputs.items() if t not in ("String", "Binary")}, (
        f"{where}: FMPy recorded {result.dtype.names}, outputs {model.outputs}"
    )
    assert len(result) == len(run.times), f"{where}: FMPy gave {len(result)} rows, cosim {len(run.times)}"
    for k, t in enumerate(run.times):
        assert_time_close(t, float(result["time"][k]), f"{where} row {k} (cosim vs FMPy)")
    for name in recorded:
        type_ = model.outputs[name]
        for k in range(len(result)):
            want = fmpy_value(result[name][k], type_)
            got = run.columns[name][k]
            assert got == want, f"{where}.{name} at row {k} (t = {run.times[k]}): cosim {got!r}, FMPy {want!r}"
    return len(recorded)


@pytest.mark.parametrize("model", FMI3_MODELS)
def test_cosim_reproduces_the_fmi3_reference_result(fmi3, model):
    m, run, _ = fmi3(model)
    assert_reproduces_reference(m, run, f"FMI 3 {model}")


@pytest.mark.parametrize("model", FMI3_MODELS)
def test_fmpy_agrees_with_cosim_on_fmi3(fmi3, model):
    m, run, result = fmi3(model)
    assert assert_same_as_fmpy(m, run, result, f"FMI 3 {model}") >= 1


def test_fmi3_stair_ends_itself_at_9_s(fmi3):
    _, run, result = fmi3("Stair")
    assert_time_close(run.times[-1], 9.0, "FMI 3 Stair: cosim's last row")
    assert run.columns["counter"][-1] == 10, f"FMI 3 Stair: last counter {run.columns['counter'][-1]}"
    assert_time_close(float(result["time"][-1]), 9.0, "FMI 3 Stair: FMPy's last row")
    ended = [line for line in run.proc.stdout.splitlines() if line.startswith("ended:")]
    assert len(ended) == 1 and "terminateSimulation" in ended[0], (
        f"FMI 3 Stair: expected one `ended:` line naming terminateSimulation:\n{run.proc.stdout}"
    )


# Start values at the edges of each type's range: (cosim TOML, FMPy start value).
EDGES = {
    "Float32_continuous_input": ("0.1", 0.1),
    "Float64_continuous_input": ("-1e-300", -1e-300),
    "Int8_input": ("-128", -128),
    "UInt8_input": ("255", 255),
    "Int16_input": ("-32768", -32768),
    "UInt16_input": ("65535", 65535),
    "Int32_input": ("-2147483648", -2147483648),
    "UInt32_input": ("4294967295", 4294967295),
    "Int64_input": ("-9223372036854775807", -9223372036854775807),
    "UInt64_input": ('"18446744073709551615"', 18446744073709551615),
    "Boolean_input": ("true", True),
    "Enumeration_input": ("2", 2),
}


def test_fmi3_feedthrough_at_the_edges_of_every_type_agrees_with_fmpy(tmp_path):
    model = load_model("Feedthrough", "3")
    start = ", ".join(f"{n} = {toml}" for n, (toml, _) in EDGES.items())
    start += ', String_input = "a, \\"quoted\\" string", Binary_input = "00ff10"'
    run = cosim(model, tmp_path, tag="-edges", start=start)
    e = model.experiment
    result = simulate_fmu(
        str(model.path),
        fmi_type="CoSimulation",
        start_time=e.start,
        stop_time=e.stop,
        output_interval=e.step,
        start_values={n: v for n, (_, v) in EDGES.items()},
    )
    assert assert_same_as_fmpy(model, run, result, "FMI 3 Feedthrough (edges)") == 14
    # Exact, not through a float: the last digit of each 64-bit edge survives.
    assert run.columns["Int64_output"][-1] == -9223372036854775807
    assert run.columns["UInt64_output"][-1] == 18446744073709551615
    assert run.columns["String_output"][-1] == 'a, "quoted" string'
    assert run.columns["Binary_output"][-1] == "00ff10"
    assert run.columns["Float32_continuous_output"][-1] == np.float32(0.1)
