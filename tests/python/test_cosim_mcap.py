"""The Rust master `cosim` against the MCAP contract, an FMPy master, and SciPy.

`cosim run ... --out FILE` is run from the repository root through cargo; its MCAP
is read with the Python `mcap` package, validating CRCs."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd
from mcap.stream_reader import StreamReader

import reference as ref
from fmu_support import (
    CONTROLLER_FMU,
    N_STEPS,
    PLANT_FMU,
    REPO_ROOT,
    STEP_NS,
    fmpy_closed_loop,
    require_file,
    run_cosim,
)

# id -> (--set arguments, plant start, controller start)
SCENARIOS = {
    "default-nonlinear-theta0=1.0": ([], {"theta0": 1.0}, {"nonlinear": True}),
    "nonlinear-theta0=0.5": (["--set", "plant.theta0=0.5"], {"theta0": 0.5}, {"nonlinear": True}),
    "linear-theta0=0.5": (
        ["--set", "plant.theta0=0.5", "--set", "controller.nonlinear=false"],
        {"theta0": 0.5},
        {"nonlinear": False},
    ),
}
TOPICS = {"/plant": "plant", "/controller": "controller"}


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("cosim")


def cosim_to_file(args: list[str], out: Path) -> Path:
    require_file(PLANT_FMU)
    require_file(CONTROLLER_FMU)
    proc = run_cosim(["run", *args, "--out", str(out)])
    assert proc.returncode == 0, (
        f"cosim {' '.join(args)} exited {proc.returncode}\nstdout:\n{proc.stdout}\nstderr:\n{proc.stderr[-4000:]}"
    )
    assert out.is_file(), f"cosim did not write {out}"
    return out


@pytest.fixture(scope="module")
def mcap_file(out_dir):
    """scenario id -> MCAP path, each scenario run once per module."""
    cache = {}

    def get(scenario_id: str) -> Path:
        if scenario_id not in cache:
            args = SCENARIOS[scenario_id][0]
            cache[scenario_id] = cosim_to_file(args, out_dir / f"{scenario_id}.mcap")
        return cache[scenario_id]

    return get


@lru_cache(maxsize=None)
def read_mcap(path: Path):
    """{topic: [(log_time, publish_time, sequence, decoded JSON)]}, schemas and channels
    by topic, metadata, read with CRC validation of every chunk."""
    messages: dict[str, list] = {}
    schemas: dict[str, object] = {}
    channels: dict[str, object] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            messages.setdefault(channel.topic, []).append(
                (message.log_time, message.publish_time, message.sequence, json.loads(message.data))
            )
            schemas[channel.topic] = schema
            channels[channel.topic] = channel
        summary = reader.get_summary()
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
    for channel in summary.channels.values():
        channels.setdefault(channel.topic, channel)
        schemas.setdefault(channel.topic, summary.schemas.get(channel.schema_id))
    return messages, schemas, channels, metadata, summary


def trajectories(path: Path):
    messages = read_mcap(path)[0]
    return {topic: [m[3] for m in messages[topic]] for topic in TOPICS}


# ------------------------------------------------------------------ contract
@pytest.mark.parametrize("scenario", SCENARIOS.keys())
def test_mcap_layout(mcap_file, plant_fmu, controller_fmu, scenario):
    path = mcap_file(scenario)
    messages, schemas, channels, _, summary = read_mcap(path)
    fmus = {"/plant": plant_fmu, "/controller": controller_fmu}
    for topic, fmu in fmus.items():
        assert topic in messages, f"no messages on {topic}; topics: {sorted(messages)}"
        assert channels[topic].message_encoding == "json"
        assert schemas[topic] is not None and schemas[topic].encoding == "jsonschema"
        recs = messages[topic]
        assert len(recs) in (N_STEPS, N_STEPS + 1), f"{topic}: {len(recs)} messages for a 10 s run at 20 ms"
        for k, (log_time, publish_time, sequence, data) in enumerate(recs):
            assert log_time == k * STEP_NS, f"{topic} message {k}: log_time {log_time}, expected {k * STEP_NS}"
            assert publish_time == log_time
            assert sequence == k
            expected = set(fmu.names("input", "output"))
            assert set(data) == expected, f"{topic} message {k}: keys {sorted(data)}, expected {sorted(expected)}"
    assert summary.statistics.message_count == sum(len(v) for v in messages.values())


def test_mcap_file_crcs_and_chunks(mcap_file):
    """The whole file streamed with CRC validation (chunks and the data section);
    the data is chunked and compressed."""
    path = mcap_file("default-nonlinear-theta0=1.0")
    data_end = None
    n_messages = 0
    with open(path, "rb") as f:
        # Chunks broken up with their CRCs checked, and the data section CRC.
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, DataEnd):
                data_end = record
            n_messages += type(record).__name__ == "Message"
    assert data_end is not None and data_end.data_section_crc != 0, "no data section CRC to validate"
    assert n_messages == read_mcap(path)[4].statistics.message_count
    with open(path, "rb") as f:
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert chunks, "the MCAP file has no chunks"
    assert all(c.compression in ("zstd", "lz4") for c in chunks), [c.compression for c in chunks]
    assert all(c.uncompressed_crc != 0 for c in chunks), "a chunk without CRC"


def test_metadata_names_scenario_guids_and_version(mcap_file, plant_fmu, controller_fmu):
    metadata = read_mcap(mcap_file("nonlinear-theta0=0.5"))[3]
    assert metadata, "no metadata record"
    text = json.dumps(metadata)
    assert plant_fmu.md.guid in text and controller_fmu.md.guid in text, metadata
    assert "theta0" in text and "0.5" in text, "the resolved scenario (with the --set override) is not recorded"
    assert "version" in text.lower()


def test_same_scenario_twice_is_byte_identical(mcap_file, out_dir):
    first = mcap_file("linear-theta0=0.5")
    second = cosim_to_file(SCENARIOS["linear-theta0=0.5"][0], out_dir / "again.mcap")
    assert first.read_bytes() == second.read_bytes()


# ----------------------------------------------------------- FMPy master, 1e-12
@pytest.mark.parametrize("scenario", SCENARIOS.keys())
def test_fmpy_master_matches_mcap(mcap_file, plant_fmu, controller_fmu, scenario):
    _, plant_start, ctrl_start = SCENARIOS[scenario]
    got = trajectories(mcap_file(scenario))
    plant_rec, ctrl_rec = fmpy_closed_loop(plant_fmu, controller_fmu, plant_start, ctrl_start)
    want = {"/plant": plant_rec, "/controller": ctrl_rec}
    worst = (0.0, None)
    for topic in TOPICS:
        n = len(got[topic])
        for k in range(n):
            for name, value in want[topic][k].items():
                err = abs(got[topic][k][name] - value)
                if err > worst[0]:
                    worst = (err, f"{topic}.{name} at k = {k}: MCAP {got[topic][k][name]!r}, FMPy {value!r}")
    print(f"cosim {scenario}: max |MCAP - FMPy master| = {worst[0]:.3e} over {len(got['/plant'])} points")
    assert worst[0] <= 1e-12, f"max difference {worst[0]:.3e}: {worst[1]}"


# ----------------------------------------------------------- SciPy, 1e-6 rad
@pytest.mark.parametrize("scenario", SCENARIOS.keys())
def test_scipy_reference_matches_mcap(mcap_file, scenario):
    _, plant_start, ctrl_start = SCENARIOS[scenario]
    got = trajectories(mcap_file(scenario))
    theta = np.array([m["theta"] for m in got["/plant"]])
    n = len(theta) - 1
    want = ref.closed_loop_cached(plant_start["theta0"], ctrl_start["nonlinear"], N_STEPS)
    err = np.abs(theta - want["theta"][: n + 1])
    k = int(np.argmax(err))
    print(f"cosim {scenario}: max |theta error| vs SciPy = {err[k]:.3e} rad at t = {k * 0.02:.2f} s")
    assert err[k] <= 1e-6, f"max |theta error| = {err[k]:.3e} rad at t = {k * 0.02:.2f} s (MCAP {theta[k]!r}, SciPy {want['theta'][k]!r})"
    z = np.array([m["z"] for m in got["/plant"]])
    assert np.max(np.abs(z - want["z"][: n + 1])) <= 1e-6
    u = np.array([m["u"] for m in got["/controller"]])
    assert np.max(np.abs(u - want["u"][: n + 1])) <= 1e-3


# ------------------------------------------------------------ JSON Schemas
@pytest.mark.parametrize("scenario", SCENARIOS.keys())
def test_every_message_validates_against_its_schema(mcap_file, plant_fmu, controller_fmu, scenario):
    messages, schemas, _, _, _ = read_mcap(mcap_file(scenario))
    checked = 0
    for topic, recs in messages.items():
        schema_record = schemas[topic]
        assert schema_record is not None, f"{topic} has no schema"
        assert schema_record.encoding == "jsonschema", f"{topic}: schema encoding {schema_record.encoding!r}"
        schema = json.loads(schema_record.data)
        cls = jsonschema.validators.validator_for(schema)
        cls.check_schema(schema)
        validator = cls(schema)
        for k, rec in enumerate(recs):
            errors = sorted(validator.iter_errors(rec[3]), key=str)
            assert not errors, f"{topic} message {k} does not validate: {errors[0].message}"
            checked += 1
    assert checked >= 2 * N_STEPS


def test_schemas_describe_every_variable(mcap_file, plant_fmu, controller_fmu):
    """Generated from the modelDescription: each input and output with its type, unit
    and description; a message missing a variable or with a string value fails."""
    messages, schemas, _, _, _ = read_mcap(mcap_file("default-nonlinear-theta0=1.0"))
    for topic, fmu in (("/plant", plant_fmu), ("/controller", controller_fmu)):
        schema = json.loads(schemas[topic].data)
        props = schema.get("properties", {})
        for name in fmu.names("input", "output"):
            assert name in props, f"{topic} schema lacks {name}"
            prop = props[name]
            assert prop.get("type") in ("number", ["number"]), (name, prop)
            assert prop.get("description"), (name, prop)
            unit = fmu.var(name).unit
            if unit:
                assert unit in json.dumps(prop), f"{topic}.{name}: unit {unit} missing from {prop}"
        validator = jsonschema.validators.validator_for(schema)(schema)
        sample = dict(messages[topic][0][3])
        name = fmu.names("output")[0]
        bad = dict(sample, **{name: "not a number"})
        assert not validator.is_valid(bad), f"{topic} schema accepts a string {name}"
        missing = {k: v for k, v in sample.items() if k != name}
        assert not validator.is_valid(missing), f"{topic} schema accepts a message without {name}"


# --------------------------------------------------------- scenario file
def test_scenario_file_equals_set_overrides(mcap_file, out_dir, plant_path, controller_path):
    # The default scenario's file with the FMUs' absolute paths and the start values of
    # the overrides written into it.
    text = (REPO_ROOT / "scenarios" / "default.toml").read_text()
    for old, new in (
        ('"../target/fmu/InvertedPendulum.fmu"', json.dumps(str(plant_path))),
        ('"../target/fmu/NonlinearController.fmu"', json.dumps(str(controller_path))),
        ("start = { theta0 = 1.0 }", "start = { theta0 = 0.5 }"),
        ("start = { nonlinear = true }", "start = { nonlinear = false }"),
    ):
        assert text.count(old) == 1, f"scenarios/default.toml has no single {old}"
        text = text.replace(old, new)
    scenario = out_dir / "linear.toml"
    scenario.write_text(text)
    from_file = cosim_to_file([str(scenario)], out_dir / "from-file.mcap")
    assert trajectories(from_file) == trajectories(mcap_file("linear-theta0=0.5"))
