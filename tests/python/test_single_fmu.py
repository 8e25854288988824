"""`cosim run MODEL.fmu`: one FMU on its own, as fmusim and FMPy run it.

1. Every Reference FMU (FMI 2.0 and 3.0) runs from its DefaultExperiment and writes a
   CSV whose columns are `time` and its outputs by bare name, equal to its reference
   result column by column (the equality of test_reference_fmus.py: values exactly,
   times within 1e-12 s). Feedthrough gives no step; it runs at its reference's.
2. Input files drive Feedthrough (FMI 2.0 and 3.0): the file the Reference FMUs ship
   (`Feedthrough_in.csv`) and files written here with events (a repeated time, held
   columns that change between grid points). FMPy 0.3.32's `simulate_fmu(...,
   input=...)` is given the same signals (as a structured array of the exact types,
   so that Int64 and UInt64 never pass through a double) and its FMI calls are
   logged: at every time FMPy steps from, the values it set last are the values
   cosim set at that time (read from the MCAP, which records the inputs as set), and
   both step from the same times (the steps are cut at the input events). Recorded
   outputs are not compared: cosim records a point after setting its inputs and
   before the step, FMPy after the step and before the next inputs, so a feedthrough
   output shows one point later there.
"""

from __future__ import annotations

import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from mcap.reader import make_reader

from fmu_support import run_cosim
from test_reference_fmus import (
    FMI3_MODELS,
    MODELS,
    REFERENCE_DIR,
    assert_time_close,
    fmu_path,
    load_model,
    parse_value,
    read_csv_file,
    require_fixture,
)


def cosim_ok(args: list[str]):
    proc = run_cosim(args)
    assert proc.returncode == 0, f"cosim {' '.join(args)}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr[-4000:]}"
    return proc


# ------------------------------------------------------------ 1. reference results
CASES = [(m, "2") for m in MODELS] + [(m, "3") for m in FMI3_MODELS]


@pytest.mark.parametrize("model,fmi", CASES, ids=[f"fmi{f}-{m}" for m, f in CASES])
def test_cosim_run_fmu_reproduces_the_reference_result(tmp_path, model, fmi):
    m = load_model(model, fmi)
    out = tmp_path / f"{model}.csv"
    step = [] if read_model_description(str(m.path)).defaultExperiment.stepSize else ["--step", str(m.experiment.step)]
    cosim_ok(["run", str(m.path), "--csv", str(out), "--no-mcap", *step])
    header, body = read_csv_file(out)
    # time and the outputs by bare name, in modelDescription order.
    assert header == ["time", *m.outputs], header
    assert len(body) == len(m.reference_times), f"{len(body)} rows, reference {len(m.reference_times)}"
    for k, row in enumerate(body):
        assert_time_close(float(row[0]), m.reference_times[k], f"{model} row {k}")
    for j, (name, type_) in enumerate(m.outputs.items(), start=1):
        for k, row in enumerate(body):
            got = parse_value(row[j], type_, f"{out} row {k} {name}")
            assert got == m.reference[name][k], f"{model}.{name} row {k}: {got!r} against {m.reference[name][k]!r}"


# --------------------------------------------------------------- 2. input files
SETTER = re.compile(r"^fmi[23]Set(\w+)\(.*?(?:vr|valueReferences)=\[([^\]]*)\].*?(?:value|values)=\[([^\]]*)\]")
STEP = re.compile(r"^fmi[23]DoStep\(.*?currentCommunicationPoint=([^,]+),")


def logged_number(text: str):
    """A value of FMPy's call log: an int exactly, a float, or a Boolean as 0/1."""
    if text in ("True", "False"):
        return int(text == "True")
    if re.fullmatch(r"-?[0-9]+", text):
        return int(text)
    return float(text)


def fmpy_values_set(fmu: Path, signals: np.ndarray, stop: float, step: float) -> dict[float, dict]:
    """Per time FMPy steps from: the value it set last for every value reference."""
    calls: list[str] = []
    simulate_fmu(
        str(fmu),
        stop_time=stop,
        output_interval=step,
        input=signals,
        fmi_call_logger=calls.append,
    )
    current: dict = {}
    at: dict[float, dict] = {}
    for line in calls:
        if m := SETTER.match(line):
            vrs = [int(v) for v in m.group(2).split(",")]
            values = [logged_number(v.strip()) for v in m.group(3).split(",")]
            current.update(zip(vrs, values))
        elif m := STEP.match(line):
            at[float(m.group(1))] = dict(current)
    return at


def cosim_inputs(fmu: Path, csv_text: str, tmp_path: Path, stop: float, step: float):
    """cosim's recorded inputs, per time: {time: {name: value}}."""
    csv_path = tmp_path / "inputs.csv"
    csv_path.write_text(csv_text)
    mcap = tmp_path / "inputs.mcap"
    cosim_ok([
        "run", str(fmu), "--input-file", str(csv_path), "--stop-time", str(stop), "--step", str(step),
        "--out", str(mcap),
    ])
    reader = make_reader(io.BytesIO(mcap.read_bytes()))
    points = {}
    for _schema, channel, message in reader.iter_messages(topics=["/Feedthrough"]):
        points[message.log_time / 1e9] = json.loads(message.data)
    return points


def compare_with_fmpy(fmu: Path, csv_text: str, signals: np.ndarray, tmp_path: Path, stop: float, step: float):
    md = read_model_description(str(fmu))
    by_name = {v.name: v for v in md.modelVariables}
    names = [n for n in signals.dtype.names[1:]]
    ours = cosim_inputs(fmu, csv_text, tmp_path, stop, step)
    theirs = fmpy_values_set(fmu, signals, stop, step)
    our_times = sorted(ours)
    # Both step from the same times: every point but the last (the stop time).
    assert len(theirs) == len(our_times) - 1, (sorted(theirs), our_times)
    for (t_fmpy, values), t in zip(sorted(theirs.items()), our_times):
        assert math.isclose(t_fmpy, t, rel_tol=0, abs_tol=1e-9), (t_fmpy, t)
        for name in names:
            vr = by_name[name].valueReference
            got = ours[t][name]
            want = values[vr]
            if isinstance(got, bool):
                got = float(got)
            if by_name[name].type == "Float32":
                # Both set a float; the JSON holds its shortest text.
                assert math.isclose(float(np.float32(got)), float(np.float32(want)), rel_tol=1e-6), (name, t, got, want)
            elif by_name[name].type in ("Float64", "Real"):
                # Times differ in the last bits (FMPy 0.30000000000000004, cosim 0.3).
                assert math.isclose(float(got), want, rel_tol=1e-12, abs_tol=1e-12), (name, t, got, want)
            else:
                assert int(got) == int(want), (name, t, got, want)
    return ours


EVENTS_FMI3 = """time,Float32_continuous_input,Float64_continuous_input,Float64_discrete_input,Int8_input,UInt16_input,Int32_input,Int64_input,UInt64_input,Boolean_input,Enumeration_input
0.05,0.5,1,2,-128,0,-2147483648,-9223372036854775808,0,0,1
0.25,1.5,2,3,-1,1,-1,-1,1,1,2
0.25,2.5,4,5,1,2,1,1,2,0,1
0.73,3.5,8,5,1,3,1,1,2,0,1
1.0,4.5,16,6,127,65535,2147483647,9223372036854775807,18446744073709551615,1,2
"""

TYPES_FMI3 = {
    "Float32_continuous_input": np.float32,
    "Float64_continuous_input": np.float64,
    "Float64_discrete_input": np.float64,
    "Int8_input": np.int8,
    "UInt16_input": np.uint16,
    "Int32_input": np.int32,
    "Int64_input": np.int64,
    "UInt64_input": np.uint64,
    "Boolean_input": np.bool_,
    "Enumeration_input": np.int64,
}


def structured(csv_text: str, types: dict) -> np.ndarray:
    """The rows of `csv_text` as a structured array of the exact types (integers
    parsed as Python ints, never through a double)."""
    lines = csv_text.strip().splitlines()
    header = lines[0].split(",")
    dtype = [("time", np.float64)] + [(n, types[n]) for n in header[1:]]
    rows = []
    for line in lines[1:]:
        cells = line.split(",")
        row = [float(cells[0])]
        for n, c in zip(header[1:], cells[1:]):
            row.append(float(c) if types[n] in (np.float32, np.float64) else int(c))
        rows.append(tuple(row))
    return np.array(rows, dtype=dtype)


def test_feedthrough3_with_events_sets_what_fmpy_sets(tmp_path):
    fmu = fmu_path("Feedthrough", "3")
    ours = compare_with_fmpy(fmu, EVENTS_FMI3, structured(EVENTS_FMI3, TYPES_FMI3), tmp_path, 1.2, 0.1)
    # The steps are cut at the events: 0.25 (a repeated time), 0.73 (held columns).
    times = sorted(ours)
    assert any(abs(t - 0.25) < 1e-9 for t in times) and any(abs(t - 0.73) < 1e-9 for t in times), times
    assert len(times) == 15


def test_the_reference_input_file_sets_what_fmpy_sets(tmp_path):
    path = require_fixture(REFERENCE_DIR / "Feedthrough_in.csv")
    text = path.read_text()
    header = text.splitlines()[0].split(",")
    types = {n: getattr(np, n.split("_")[0].lower()) for n in header[1:]}
    ours = compare_with_fmpy(fmu_path("Feedthrough", "3"), text, structured(text, types), tmp_path, 2.0, 0.1)
    # The UInt64 input holds 0, then from t = 1 s on 2^64 - 1, exactly.
    assert ours[0.9]["UInt64_input"] == 0 and ours[1.0]["UInt64_input"] == 2**64 - 1


EVENTS_FMI2 = """time,Float64_continuous_input,Float64_discrete_input,Int32_input,Boolean_input,Enumeration_input
0,0,0,0,0,1
0.35,7,1,3,1,2
0.35,-7,2,4,0,1
1,0,3,5,1,2
"""


def test_feedthrough2_with_events_sets_what_fmpy_sets(tmp_path):
    types = {
        "Float64_continuous_input": np.float64,
        "Float64_discrete_input": np.float64,
        "Int32_input": np.int32,
        "Boolean_input": np.bool_,
        "Enumeration_input": np.int32,
    }
    ours = compare_with_fmpy(fmu_path("Feedthrough", "2"), EVENTS_FMI2, structured(EVENTS_FMI2, types), tmp_path, 1.5, 0.1)
    assert ours[0.35]["Int32_input"] == 4 and ours[0.3]["Int32_input"] == 0


# ------------------------------------------------ 3. the scenario with a source
def test_the_controller_driven_open_loop_by_a_csv_answers_with_the_control_law(tmp_path):
    """scenarios/controller-open-loop.toml: the controller FMU fed theta and z from a
    CSV (rows every 15 ms, linear between them, sampled at 20 ms). The values set are
    the file's, interpolated; u is the sampled law of tests/python/reference.py."""
    import reference as ref
    from fmu_support import CONTROLLER_FMU, REPO_ROOT

    require_fixture(CONTROLLER_FMU)
    scenario = REPO_ROOT / "scenarios" / "controller-open-loop.toml"
    table = np.loadtxt(REPO_ROOT / "scenarios" / "controller-open-loop.csv", delimiter=",", skiprows=1)
    mcap = tmp_path / "open-loop.mcap"
    cosim_ok(["run", str(scenario), "--out", str(mcap)])
    reader = make_reader(io.BytesIO(mcap.read_bytes()))
    times, thetas, zs, us = [], [], [], []
    given = []
    for _schema, channel, message in reader.iter_messages(topics=["/controller", "/measured"]):
        data = json.loads(message.data)
        if channel.topic == "/measured":
            given.append(data)
            continue
        times.append(message.log_time / 1e9)
        thetas.append(data["theta"])
        zs.append(data["z"])
        us.append(data["u"])
    assert len(times) == 101 and len(given) == 101
    t = np.array(times)
    for column, values in (("theta", thetas), ("z", zs)):
        expected = np.interp(t, table[:, 0], table[:, 1 if column == "theta" else 2])
        assert np.allclose(values, expected, rtol=0, atol=1e-12), column
        assert [g[column] for g in given] == values, "the source's topic holds what it set"
    law = ref.drive_controller(thetas, zs)
    assert np.allclose(us, law["u"], rtol=1e-12, atol=1e-12), np.max(np.abs(np.array(us) - law["u"]))
