"""`cosim run MODEL.fmu --interface model-exchange`: the master integrates an FMU
itself, with explicit Euler or SUNDIALS CVODE, events and all, and in a scenario mixes
such an instance with Co-Simulation ones.

1. The Reference FMUs that have <ModelExchange> (FMI 2.0 BouncingBall, Dahlquist,
   Feedthrough, Stair, VanDerPol; FMI 3.0 BouncingBall, Dahlquist, Feedthrough, Stair),
   and Feedthrough (FMI 2.0 and 3.0) driven by the reference input file, each for the
   start, stop and step of its reference result, with CVODE at --rtol 1e-6 and with
   Euler whose step is the communication step:
   a. within the FMI cross-check band of the reference result
      (`fmpy.cross_check.validate_result`: around the reference a band 10 % of the
      signal's range wide, widened by 10 samples either way on a 1000-sample grid; a
      variable fails with more than 10 % of the result's samples outside it). The
      reference result of Feedthrough was made without inputs; driven by the input
      file, its reference is the file itself: every integer output equals the input
      of its type, -128 .. before t = 1 s and 127 .. from t = 1 s on.
   b. Euler: equal to FMPy's `simulate_fmu(fmi_type='ModelExchange', solver='Euler')`
      given the same start, stop, output_interval and input: times within 1e-12 s,
      Reals within 1e-12, the rest exactly. FMPy's Euler takes one step per output
      interval, as ours does with --solver-step equal to the step.
   c. CVODE: within the cross-check band of FMPy's CVode at the same rtol.
   Where the two tools record differently by design, the comparison says so:
   - FMPy's Euler keeps the event indicators from before an event, so the step after
     a bounce sees a sign change that is none and handles an event that changes
     nothing: a second, identical row at that time (BouncingBall: 0.46 and 0.47,
     1.12 and 1.13, ...). Ours re-evaluates the indicators after every event. FMPy's
     rows whose time repeats with identical values are collapsed into one.
   - An input event from an input file is one row in ours (after the event, the
     Co-Simulation rule); FMPy records the row before it as well, which is dropped.
   - Stair ends itself in its event iteration at t = 9 s: ours records the row after
     that last event (9, 10), as fmusim does and as the reference result ends; FMPy's
     Model Exchange loop breaks without it and ends with (9, 9).
2. Stair's time events (t = 1 .. 9 s, on the communication grid) are each two rows:
   the counter before, then after.
3. BouncingBall's first bounce (the first repeated time in the CSV) with CVODE at
   --rtol 1e-8 is within 1e-6 s of sqrt(2 h0 / -g), h0 and g the model description's
   start values.
4. The plant alone as Model Exchange (CVODE, --rtol 1e-10), open loop from
   theta0 = 0.1 rad for 10 s, is within 1e-7 rad (and 1e-7 m) of the SciPy solution
   of tests/python/reference.py (DOP853 at 1e-12; CVODE's own error at rtol 1e-10 is
   a few 1e-8 rad); its FMI 2.0 and 3.0 builds give the same CSV bit for bit.
5. The closed loop of scenarios/default.toml with the plant as Model Exchange (CVODE,
   rtol 1e-10) beside the Co-Simulation controller: theta within 1e-6 rad of the
   default scenario's (the plant as Co-Simulation) at every point.
6. The summary's note: an FMU with both interfaces runs as Co-Simulation unless told
   otherwise; --interface model-exchange names the solver and its settings; a copy
   with the <CoSimulation> element removed runs as Model Exchange by itself, and gives
   the same CSV as the original told --interface model-exchange.

The fixtures are read from <repo root>/../shared/reference-fmus/ and target/fmu/; a
missing file FAILS the test with the path where it was expected.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.cross_check import validate_result

import reference as ref
from fmu_support import FMU_DIR, PLANT_FMU, REPO_ROOT, require_file
from test_reference_fmus import (
    REFERENCE_DIR,
    TIME_TOLERANCE,
    assert_time_close,
    fmpy_value,
    fmu_path,
    load_model,
    parse_value,
    read_csv_file,
    require_fixture,
)
from test_single_fmu import cosim_ok, structured

CVODE_RTOL = 1e-6
REAL_TOLERANCE = 1e-12
TEXT_TYPES = ("String", "Binary")
FLOAT_TYPES = ("Real", "Float64", "Float32")


# ------------------------------------------------------------------ the cases
@dataclass(frozen=True)
class Case:
    model: str
    fmi: str
    with_input: bool = False

    @property
    def id(self) -> str:
        return f"fmi{self.fmi}-{self.model}" + ("-input" if self.with_input else "")


CASES = [Case(m, "2") for m in ("BouncingBall", "Dahlquist", "Feedthrough", "Stair", "VanDerPol")]
CASES += [Case(m, "3") for m in ("BouncingBall", "Dahlquist", "Feedthrough", "Stair")]
CASES += [Case("Feedthrough", "2", True), Case("Feedthrough", "3", True)]
IDS = [c.id for c in CASES]
SOLVERS = ("cvode", "euler")


def input_columns(case: Case, out_dir: Path) -> tuple[Path, np.ndarray, list[float]]:
    """The reference input file, cut to the columns that are inputs of this build (the
    FMI 2.0 Feedthrough has Int32_input only); FMPy's copy of it as a structured array
    of the exact types; and its input-event times (where a column changes)."""
    source = require_fixture(REFERENCE_DIR / "Feedthrough_in.csv")
    lines = source.read_text().strip().splitlines()
    header = lines[0].split(",")
    md = read_model_description(str(fmu_path(case.model, case.fmi)))
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    keep = [0] + [j for j, name in enumerate(header) if name in inputs]
    assert len(keep) >= 2, f"{source}: no column names an input of {case.id}: {header}"
    text = "\n".join(",".join(line.split(",")[j] for j in keep) for line in lines) + "\n"
    path = out_dir / f"{case.id}_in.csv"
    path.write_text(text)
    kept = [header[j] for j in keep[1:]]
    signals = structured(text, {n: getattr(np, n.split("_")[0].lower()) for n in kept})
    rows = [line.split(",") for line in text.strip().splitlines()[1:]]
    events = [float(b[0]) for a, b in zip(rows, rows[1:]) if a[1:] != b[1:] or a[0] == b[0]]
    assert events, f"{path}: no input event"
    return path, signals, events


# ------------------------------------------------------------------ the runs
@dataclass
class Run:
    stdout: str
    times: list[float]
    columns: dict[str, list]  # output name -> parsed values, one per row


def read_run(csv_path: Path, outputs: dict[str, str], stdout: str) -> Run:
    header, body = read_csv_file(csv_path)
    # A single FMU's CSV: time, then its outputs by bare name in modelDescription order.
    assert header == ["time", *outputs], f"{csv_path}: columns {header}, expected time and {list(outputs)}"
    columns = {
        n: [parse_value(row[j], outputs[n], f"{csv_path} row {k} {n}") for k, row in enumerate(body)]
        for j, n in enumerate(outputs, start=1)
    }
    return Run(stdout, [float(row[0]) for row in body], columns)


def run_me(case: Case, solver: str, out_dir: Path):
    """Our Model Exchange run of `case` with `solver`; returns (Model, Run, the input
    file's signals and events, or None)."""
    m = load_model(case.model, case.fmi)
    md = read_model_description(str(m.path))
    assert md.modelExchange is not None, f"{m.path} has no <ModelExchange>"
    e = m.experiment
    csv_path = out_dir / f"{case.id}-{solver}.csv"
    args = [
        "run", str(m.path), "--interface", "model-exchange", "--solver", solver,
        "--start-time", repr(e.start), "--stop-time", repr(e.stop), "--step", repr(e.step),
        "--csv", str(csv_path), "--no-mcap",
    ]
    args += ["--rtol", repr(CVODE_RTOL)] if solver == "cvode" else ["--solver-step", repr(e.step)]
    inputs = None
    if case.with_input:
        path, signals, events = input_columns(case, out_dir)
        args += ["--input-file", str(path)]
        inputs = (signals, events)
    proc = cosim_ok(args)
    return m, read_run(csv_path, m.outputs, proc.stdout), inputs


def fmpy_me(case: Case, solver: str, out_dir: Path):
    """FMPy's Model Exchange run of `case` with the same start, stop, output interval,
    input and (CVode) rtol."""
    m = load_model(case.model, case.fmi)
    e = m.experiment
    kwargs = dict(
        fmi_type="ModelExchange",
        start_time=e.start,
        stop_time=e.stop,
        output_interval=e.step,
    )
    if solver == "cvode":
        kwargs.update(solver="CVode", relative_tolerance=CVODE_RTOL)
    else:
        # One Euler step per output interval (FMPy's step_size is only checked to
        # divide it).
        kwargs.update(solver="Euler", step_size=e.step)
    if case.with_input:
        kwargs["input"] = input_columns(case, out_dir)[1]
    return simulate_fmu(str(m.path), **kwargs)


@pytest.fixture(scope="module")
def ours(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("cosim-me")
    cache = {}

    def get(case: Case, solver: str):
        if (case, solver) not in cache:
            cache[case, solver] = run_me(case, solver, out_dir)
        return cache[case, solver]

    return get


@pytest.fixture(scope="module")
def fmpy(tmp_path_factory):
    out_dir = tmp_path_factory.mktemp("fmpy-me")
    cache = {}

    def get(case: Case, solver: str):
        if (case, solver) not in cache:
            cache[case, solver] = fmpy_me(case, solver, out_dir)
        return cache[case, solver]

    return get


# ------------------------------------------------------- rows and the band
def as_float(value) -> float:
    if isinstance(value, str):  # a Boolean's text
        assert value in ("true", "false"), value
        return 1.0 if value == "true" else 0.0
    return float(value)


def band_array(times, columns: dict[str, list]) -> np.ndarray:
    """Time and the numeric columns as a structured float array, as the cross-check
    validation reads results."""
    array = np.zeros(len(times), dtype=[("time", np.float64)] + [(n, np.float64) for n in columns])
    array["time"] = times
    for name, values in columns.items():
        array[name] = [as_float(v) for v in values]
    return array


def numeric(outputs: dict[str, str]) -> list[str]:
    return [n for n, t in outputs.items() if t not in TEXT_TYPES]


def assert_in_band(result: np.ndarray, reference: np.ndarray, where: str) -> None:
    # The band spans the reference's own time range (Stair's ends at 9 s).
    with warnings.catch_warnings():
        # SciPy warns about the module path FMPy imports its filters from.
        warnings.simplefilter("ignore", DeprecationWarning)
        problem = validate_result(result, reference, reference["time"][0], reference["time"][-1])
    assert problem is None, f"{where}: {problem}"


def fmpy_rows(result, names: list[str], types: dict[str, str]) -> list[tuple[float, tuple]]:
    return [
        (float(row["time"]), tuple(fmpy_value(row[n], types[n]) for n in names))
        for row in result
    ]


def our_rows(run: Run, names: list[str]) -> list[tuple[float, tuple]]:
    return [(t, tuple(run.columns[n][k] for n in names)) for k, t in enumerate(run.times)]


def collapse_identical_repeats(rows):
    """FMPy's Euler handles a spurious event one step after each real one (see the
    module docstring): the same time again with the same values. Those rows go."""
    kept = []
    for t, values in rows:
        if kept and kept[-1][0] == t and kept[-1][1] == values:
            continue
        kept.append((t, values))
    return kept


def drop_rows_before_input_events(rows, events: list[float], where: str):
    """FMPy records an input event as two rows, before and after; ours only the
    second (the Co-Simulation rule). The first of FMPy's two goes."""
    for t_event in events:
        at = [k for k, (t, _) in enumerate(rows) if abs(t - t_event) <= TIME_TOLERANCE]
        assert len(at) == 2, f"{where}: FMPy has {len(at)} rows at the input event t = {t_event}"
        del rows[at[0]]
    return rows


def first_difference(got, want) -> str:
    for k, (g, w) in enumerate(zip(got, want)):
        if abs(g[0] - w[0]) > TIME_TOLERANCE or g[1] != w[1]:
            return f"row {k}: cosim {g}, FMPy {w}"
    return "the end of the shorter"


def assert_rows_equal(got, want, types: list[str], where: str) -> None:
    assert len(got) == len(want), (
        f"{where}: cosim {len(got)} rows, FMPy {len(want)}; the first difference at {first_difference(got, want)}"
    )
    for k, ((t, values), (t_fmpy, values_fmpy)) in enumerate(zip(got, want)):
        assert_time_close(t, t_fmpy, f"{where} row {k}")
        for type_, a, b in zip(types, values, values_fmpy):
            same = abs(float(a) - float(b)) <= REAL_TOLERANCE if type_ in FLOAT_TYPES else a == b
            assert same, f"{where} row {k} (t = {t}): cosim {values}, FMPy {values_fmpy}"


def split_stair_tail(rows, where: str):
    """Stair ends itself in the event iteration at 9 s: ours ends (9, 9), (9, 10), the
    reference result ends (9, 10), and FMPy's Model Exchange run breaks out of the
    event iteration without recording the row after the event, ending (9, 9). Returns
    our rows without that last one, to compare with FMPy's."""
    (t_before, before), (t_after, after) = rows[-2], rows[-1]
    assert_time_close(t_before, 9.0, f"{where}: the row before the last event")
    assert_time_close(t_after, 9.0, f"{where}: the row after the last event")
    assert before == (9,) and after == (10,), f"{where}: the run ends {rows[-2:]}, expected (9, 9), (9, 10)"
    return rows[:-1]


# ------------------------------------------------------------- 1a. the reference
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_within_the_cross_check_band_of_the_reference_result(ours, case, solver):
    m, run, inputs = ours(case, solver)
    names = numeric(m.outputs)
    where = f"{case.id} ({solver})"
    assert len(run.times) >= 2, f"{where}: {len(run.times)} rows"
    assert_time_close(run.times[0], m.reference_times[0], f"{where}: the first row")
    assert_time_close(run.times[-1], m.reference_times[-1], f"{where}: the last row")
    # Text outputs have no band: they are what the reference has, at every row.
    for name in (n for n, t in m.outputs.items() if t in TEXT_TYPES):
        assert set(run.columns[name]) == set(m.reference[name]), f"{where}.{name}: {set(run.columns[name])}"
    if not case.with_input:
        result = band_array(run.times, {n: run.columns[n] for n in names})
        reference = band_array(m.reference_times, {n: m.reference[n] for n in names})
        assert_in_band(result, reference, where)
        return
    # Driven by the input file, the reference is the file: each integer output is the
    # input of its type, held, the new value from the input event on (one row there).
    signals, events = inputs
    assert events == [1.0], events
    driven = [n for n in signals.dtype.names[1:]]
    for name in driven:
        output = name.replace("_input", "_output")
        for k, t in enumerate(run.times):
            row = 0 if t < events[0] - TIME_TOLERANCE else 1
            want = int(signals[name][row])
            assert run.columns[output][k] == want, f"{where}.{output} at t = {t}: {run.columns[output][k]}, input {want}"
    # The input event is one row, after the event: no time repeats.
    assert len(set(run.times)) == len(run.times), f"{where}: repeated times {run.times}"
    # The outputs the file does not drive stay at the reference's values.
    for name in (n for n in names if n.replace("_output", "_input") not in driven):
        assert set(run.columns[name]) == set(m.reference[name]), f"{where}.{name}: {set(run.columns[name])}"


# --------------------------------------------------------------- 1b. FMPy's Euler
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_euler_equals_fmpy_euler(ours, fmpy, case):
    m, run, inputs = ours(case, "euler")
    events = inputs[1] if inputs else []
    result = fmpy(case, "euler")
    names = numeric(m.outputs)
    types = [m.outputs[n] for n in names]
    where = f"{case.id} (Euler)"
    got = our_rows(run, names)
    want = collapse_identical_repeats(fmpy_rows(result, names, m.outputs))
    want = drop_rows_before_input_events(want, events, where)
    if case.model == "Stair":
        assert want[-1][1] == (9,) and abs(want[-1][0] - 9.0) <= TIME_TOLERANCE, f"FMPy's Stair ends {want[-2:]}"
        got = split_stair_tail(got, where)
    assert_rows_equal(got, want, types, where)
    largest = max(
        (abs(float(a) - float(b)) for (_, va), (_, vb) in zip(got, want)
         for type_, a, b in zip(types, va, vb) if type_ in FLOAT_TYPES),
        default=0.0,
    )
    print(f"{where}: largest difference from FMPy's Euler {largest:.1e}")
    if case.model == "BouncingBall":
        # The bounces are there: two rows at each, v changes sign.
        bounces = [k for k in range(1, len(got)) if got[k][0] == got[k - 1][0]]
        assert len(bounces) >= 5, f"{where}: {len(bounces)} bounces"
        assert all(got[k - 1][1][1] < 0 < got[k][1][1] for k in bounces)


# --------------------------------------------------------------- 1c. FMPy's CVode
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_cvode_within_the_band_of_fmpy_cvode(ours, fmpy, case):
    m, run, _ = ours(case, "cvode")
    result = fmpy(case, "cvode")
    names = numeric(m.outputs)
    where = f"{case.id} (CVODE against FMPy's CVode)"
    theirs = band_array(result["time"], {n: [fmpy_value(v, m.outputs[n]) for v in result[n]] for n in names})
    assert_in_band(band_array(run.times, {n: run.columns[n] for n in names}), theirs, where)
    if case.model == "Stair":
        split_stair_tail(our_rows(run, names), where)
        assert tuple(result[-1]) == (9.0, 9), f"FMPy's Stair ends {result[-2:]}"


# ------------------------------------------------------- 2. Stair's time events
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("fmi", ("2", "3"))
def test_each_time_event_of_stair_is_two_rows(ours, fmi, solver):
    _, run, _ = ours(Case("Stair", fmi), solver)
    rows = our_rows(run, ["counter"])
    for second in range(1, 10):
        at = [values[0] for t, values in rows if abs(t - second) <= TIME_TOLERANCE]
        assert at == [second, second + 1], (
            f"fmi{fmi}-Stair ({solver}): the rows at the time event t = {second} s hold the counter {at}, "
            f"expected {[second, second + 1]} (before, then after the event)"
        )
    # Between the events, one row per communication point: 0 .. 9 s at 0.2 s.
    assert len(rows) == 46 + 9, f"fmi{fmi}-Stair ({solver}): {len(rows)} rows, expected 46 points and 9 events"


# ------------------------------------------------------------ 3. the first bounce
@pytest.mark.parametrize("fmi", ("2", "3"))
def test_the_first_bounce_is_at_the_analytic_time(tmp_path, fmi):
    m = load_model("BouncingBall", fmi)
    path = m.path
    variables = {v.name: v for v in read_model_description(str(path)).modelVariables}
    h0, g = float(variables["h"].start), float(variables["g"].start)
    assert h0 > 0 > g, (h0, g)
    expected = math.sqrt(2 * h0 / -g)
    csv_path = tmp_path / "bounce.csv"
    proc = cosim_ok(["run", str(path), "--interface", "model-exchange", "--rtol", "1e-8", "--csv", str(csv_path), "--no-mcap"])
    run = read_run(csv_path, m.outputs, proc.stdout)
    k = next((k for k in range(1, len(run.times)) if run.times[k] == run.times[k - 1]), None)
    assert k is not None, f"FMI {fmi} BouncingBall: no repeated time in {csv_path}"
    # It is the bounce: the ball on the floor, falling before and rising after.
    assert abs(run.columns["h"][k - 1]) < 1e-6 and run.columns["v"][k - 1] < 0 < run.columns["v"][k]
    error = abs(run.times[k] - expected)
    print(f"FMI {fmi} BouncingBall, CVODE rtol 1e-8: first bounce {error:.1e} s from the analytic time")
    assert error <= 1e-6, (
        f"FMI {fmi} BouncingBall bounces at {run.times[k]!r} s, analytic {expected!r} s (error {error:.3e} s)"
    )


# ------------------------------------------------- 4. the plant alone, open loop
PLANT_FMI3 = FMU_DIR / "fmi3" / "InvertedPendulum.fmu"
PLANT_OUTPUTS = {n: "Real" for n in ("theta", "theta_dot", "z", "z_dot", "theta_enc", "z_enc")}


def plant_open_loop(path: Path, csv_path: Path):
    proc = cosim_ok([
        "run", str(require_file(path)), "--interface", "model-exchange", "--solver", "cvode", "--rtol", "1e-10",
        "--set", "theta0=0.1", "--start-time", "0", "--stop-time", "10", "--step", "0.02",
        "--csv", str(csv_path), "--no-mcap",
    ])
    return proc, read_csv_file(csv_path)


def test_the_plant_as_model_exchange_matches_scipy(tmp_path):
    md = read_model_description(str(require_file(PLANT_FMU)))
    assert md.modelExchange is not None and md.coSimulation is not None
    assert {"theta0", "u"} <= {v.name for v in md.modelVariables}
    proc, _ = plant_open_loop(PLANT_FMU, tmp_path / "plant.csv")
    assert "`InvertedPendulum` runs as Model Exchange (CVODE, rtol 1e-10" in proc.stdout, proc.stdout
    run = read_run(tmp_path / "plant.csv", PLANT_OUTPUTS, proc.stdout)
    t = np.array(run.times)
    assert len(t) == 501 and np.allclose(t, np.arange(501) * 0.02, rtol=0, atol=1e-12)
    y = ref.simulate_open_loop([0.1, 0.0, 0.0, 0.0], 0.0, t)
    theta_error = np.max(np.abs(np.array(run.columns["theta"]) - y[0]))
    z_error = np.max(np.abs(np.array(run.columns["z"]) - y[2]))
    print(f"plant as Model Exchange, CVODE rtol 1e-10, against SciPy: theta {theta_error:.1e} rad, z {z_error:.1e} m")
    assert theta_error <= 1e-7, f"theta: max error {theta_error:.3e} rad against SciPy"
    assert z_error <= 1e-7, f"z: max error {z_error:.3e} m against SciPy"
    # Not a trajectory that stays put: released from 0.1 rad, the pendulum falls over.
    assert np.max(np.abs(run.columns["theta"])) > 3.0


def test_the_fmi2_and_fmi3_plants_give_the_same_trajectory(tmp_path):
    _, (header2, body2) = plant_open_loop(PLANT_FMU, tmp_path / "fmi2.csv")
    _, (header3, body3) = plant_open_loop(PLANT_FMI3, tmp_path / "fmi3.csv")
    assert header2 == header3 == ["time", *PLANT_OUTPUTS], (header2, header3)
    assert len(body2) == len(body3) == 501
    # The CSV holds each double's shortest round-trip text: equal text, equal bits.
    for k, (a, b) in enumerate(zip(body2, body3)):
        assert a == b, f"row {k}: FMI 2.0 {a}, FMI 3.0 {b}"


# --------------------------------------------------------- 5. the closed loop
def toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML for {value!r}")


def write_scenario(scenario: dict, path: Path) -> None:
    """The scenario's tables (scalars, [fmus.<name>], [[connections]]) as TOML."""
    lines = [f"{k} = {toml_value(v)}" for k, v in scenario.items() if not isinstance(v, (dict, list))]
    for name, entry in scenario["fmus"].items():
        lines += ["", f"[fmus.{name}]"] + [f"{k} = {toml_value(v)}" for k, v in entry.items()]
    for connection in scenario["connections"]:
        lines += ["", "[[connections]]"] + [f"{k} = {toml_value(v)}" for k, v in connection.items()]
    path.write_text("\n".join(lines) + "\n")
    assert tomllib.loads(path.read_text()) == scenario, f"{path} does not read back as the scenario written"


def theta_of(csv_path: Path) -> tuple[list[float], list[float]]:
    header, body = read_csv_file(csv_path)
    j = header.index("plant.theta")
    return [float(r[0]) for r in body], [float(r[j]) for r in body]


def test_the_closed_loop_with_the_plant_as_model_exchange(tmp_path):
    default = REPO_ROOT / "scenarios" / "default.toml"
    scenario = tomllib.loads(default.read_text())
    # The scenario's paths are relative to its directory; this copy lives elsewhere.
    for entry in scenario["fmus"].values():
        entry["path"] = str(require_file((default.parent / entry["path"]).resolve()))
    scenario["fmus"]["plant"].update(interface="model-exchange", solver="cvode", rtol=1e-10)
    me_scenario = tmp_path / "plant-me.toml"
    write_scenario(scenario, me_scenario)

    cs = cosim_ok(["run", str(default), "--csv", str(tmp_path / "cs.csv"), "--no-mcap"])
    me = cosim_ok(["run", str(me_scenario), "--csv", str(tmp_path / "me.csv"), "--no-mcap"])
    assert "`plant` runs as Model Exchange (CVODE, rtol 1e-10" in me.stdout, me.stdout
    assert "Model Exchange" not in cs.stdout, cs.stdout
    t_cs, theta_cs = theta_of(tmp_path / "cs.csv")
    t_me, theta_me = theta_of(tmp_path / "me.csv")
    assert len(t_cs) == len(t_me) == 501 and t_cs == t_me
    difference = np.max(np.abs(np.array(theta_me) - np.array(theta_cs)))
    print(f"closed loop, plant as Model Exchange (CVODE rtol 1e-10) against Co-Simulation: theta {difference:.1e} rad")
    assert difference <= 1e-6, f"theta: Model Exchange plant against Co-Simulation plant, max difference {difference:.3e} rad"
    # The controller brings the pendulum up from 1 rad: the loop is doing something.
    assert theta_cs[0] == 1.0 and abs(theta_cs[-1]) < 0.01


# --------------------------------------------------------- 6. the summary note
def notes(stdout: str) -> list[str]:
    return [line.removeprefix("note:").strip() for line in stdout.splitlines() if line.startswith("note:")]


def model_exchange_only(source: Path, target: Path) -> Path:
    """A copy of the FMU whose modelDescription.xml has no <CoSimulation> element."""
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                element = r"\s*<CoSimulation\b(?:[^>]*/>|[^>]*>.*?</CoSimulation>)"
                text, n = re.subn(element, "", data.decode("utf-8"), flags=re.S)
                assert n == 1, f"{source}: {n} <CoSimulation> elements"
                data = text.encode("utf-8")
            zout.writestr(item, data)
    md = read_model_description(str(target))
    assert md.coSimulation is None and md.modelExchange is not None
    return target


def test_the_note_says_which_interface_runs(tmp_path):
    path = fmu_path("BouncingBall", "2")
    default = cosim_ok(["run", str(path), "--no-mcap"])
    assert notes(default.stdout) == [
        "`BouncingBall` runs as Co-Simulation (--interface model-exchange integrates it here)"
    ], default.stdout
    cvode = cosim_ok(["run", str(path), "--interface", "model-exchange", "--no-mcap"])
    assert notes(cvode.stdout) == [
        "`BouncingBall` runs as Model Exchange (CVODE, rtol 1e-5, atol rtol × nominal, max step 0.01 s)"
    ], cvode.stdout
    euler = cosim_ok([
        "run", str(path), "--interface", "model-exchange", "--solver", "euler", "--solver-step", "0.001", "--no-mcap",
    ])
    assert notes(euler.stdout) == ["`BouncingBall` runs as Model Exchange (Euler, step 0.001 s)"], euler.stdout


def test_an_fmu_with_model_exchange_only_runs_as_model_exchange(tmp_path):
    original = fmu_path("BouncingBall", "2")
    copy = model_exchange_only(original, tmp_path / "BouncingBall.fmu")
    alone = cosim_ok(["run", str(copy), "--csv", str(tmp_path / "alone.csv"), "--no-mcap"])
    assert notes(alone.stdout) == [
        "`BouncingBall` runs as Model Exchange (CVODE, rtol 1e-5, atol rtol × nominal, max step 0.01 s)"
    ], alone.stdout
    # The same run as the original's through --interface model-exchange.
    told = cosim_ok([
        "run", str(original), "--interface", "model-exchange", "--csv", str(tmp_path / "told.csv"), "--no-mcap",
    ])
    assert (tmp_path / "alone.csv").read_text() == (tmp_path / "told.csv").read_text()
    assert "Model Exchange" in told.stdout
