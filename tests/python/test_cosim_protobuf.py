"""`cosim run --encoding protobuf` against `--encoding json`, decoded independently.

The protobuf MCAP is decoded with the MCAP project's own protobuf support package
(`mcap-protobuf-support`, which builds the message classes from the file's
FileDescriptorSet schema with Google's `protobuf`), and must hold exactly the values of
the JSON file: the same topics, times and sequence numbers, and every field equal, with
the field names the FMI names (carried by each field's `json_name`)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from google.protobuf import descriptor_pb2
from google.protobuf.json_format import MessageToDict
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from fmu_support import CONTROLLER_FMU, PLANT_FMU, REPO_ROOT, require_file, run_cosim

REFERENCE_FMUS = REPO_ROOT.parent / "shared" / "reference-fmus" / "fmi2"


def run(args: list[str], out: Path) -> Path:
    proc = run_cosim(["run", *args, "--out", str(out)])
    assert proc.returncode == 0, f"cosim {args} exited {proc.returncode}:\n{proc.stderr[-3000:]}"
    return out


def json_messages(path: Path):
    with path.open("rb") as f:
        reader = make_reader(f)
        return [
            (channel.topic, message.log_time, message.sequence, json.loads(message.data))
            for _, channel, message in reader.iter_messages(log_time_order=False)
        ]


def protobuf_messages(path: Path):
    """(topic, time, sequence, fields by FMI name) per message; /log stays JSON."""
    factory = DecoderFactory()
    out = []
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        encodings = {c.topic: c.message_encoding for c in summary.channels.values()}
        assert encodings.pop("/log") == "json"
        assert set(encodings.values()) == {"protobuf"}, encodings
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.topic == "/log":
                fields = json.loads(message.data)
            else:
                assert schema.encoding == "protobuf"
                decode = factory.decoder_for(channel.message_encoding, schema)
                fields = MessageToDict(decode(message.data), always_print_fields_with_no_presence=True)
            out.append((channel.topic, message.log_time, message.sequence, fields))
    return out


@pytest.mark.parametrize(
    "args",
    [
        pytest.param([], id="default-scenario"),
        pytest.param(["--set", "controller.nonlinear=false", "--stop-time", "2"], id="linear-falls"),
    ],
)
def test_protobuf_holds_exactly_the_values_of_json(tmp_path, args):
    require_file(PLANT_FMU)
    require_file(CONTROLLER_FMU)
    as_json = json_messages(run(args, tmp_path / "run.json.mcap"))
    as_protobuf = protobuf_messages(run([*args, "--encoding", "protobuf"], tmp_path / "run.pb.mcap"))
    assert len(as_json) == len(as_protobuf) > 50
    for j, p in zip(as_json, as_protobuf):
        assert j == p


def test_every_fmi2_type_and_a_string_with_commas(tmp_path):
    fmu = REFERENCE_FMUS / "Feedthrough.fmu"
    require_file(fmu)
    scenario = tmp_path / "ft.toml"
    scenario.write_text(
        "step = 0.1\nstop_time = 1\n"
        f"[fmus.ft]\npath = {json.dumps(str(fmu))}\n"
        'start = { Float64_continuous_input = -2.5e-300, Int32_input = -2147483648, '
        'Boolean_input = true, String_input = "a, \\"b\\"", Enumeration_input = 2 }\n'
    )
    as_json = json_messages(run([str(scenario)], tmp_path / "ft.json.mcap"))
    as_protobuf = protobuf_messages(run([str(scenario), "--encoding", "protobuf"], tmp_path / "ft.pb.mcap"))
    assert as_json == as_protobuf
    first = as_protobuf[0][3]
    assert first["Float64_continuous_output"] == -2.5e-300
    assert first["Int32_output"] == -2147483648
    assert first["Boolean_output"] is True
    assert first["String_output"] == 'a, "b"'
    assert first["Enumeration_output"] == 2


def test_the_schema_is_a_file_descriptor_set_named_after_the_model(tmp_path):
    path = run(["--encoding", "protobuf", "--stop-time", "0.1"], tmp_path / "s.mcap")
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    schemas = {s.name: s for s in summary.schemas.values()}
    assert {"fmi.InvertedPendulum", "fmi.NonlinearController"} <= set(schemas)
    schema = schemas["fmi.InvertedPendulum"]
    assert schema.encoding == "protobuf"
    files = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file
    assert [f.package for f in files] == ["fmi"]
    (message,) = files[0].message_type
    assert message.name == "InvertedPendulum"
    numbers = [f.number for f in message.field]
    assert numbers == list(range(1, len(numbers) + 1))
    by_name = {f.name: f for f in message.field}
    assert by_name["theta"].type == descriptor_pb2.FieldDescriptorProto.TYPE_DOUBLE
    assert by_name["theta"].json_name == "theta"


def test_every_fmi3_type_decodes_to_the_json_values(tmp_path):
    """FMI 3.0 Feedthrough at the edges of every type: the protobuf fields (float,
    double, int32, uint32, int64, uint64, bool, string, bytes) decode to the values
    of the JSON messages, 64-bit integers exactly and Binary as the same bytes."""
    import base64

    import numpy as np

    fmu = REFERENCE_FMUS.parent / "fmi3" / "Feedthrough.fmu"
    require_file(fmu)
    scenario = tmp_path / "ft3.toml"
    scenario.write_text(
        "step = 0.1\nstop_time = 1\n"
        f"[fmus.ft]\npath = {json.dumps(str(fmu))}\n"
        "start = { Float32_continuous_input = 0.1, Int8_input = -128, UInt16_input = 65535, "
        'Int64_input = -9223372036854775807, UInt64_input = "18446744073709551615", '
        'Boolean_input = true, String_input = "a, \\"b\\"", Binary_input = "00ff10", Enumeration_input = 2 }\n'
    )
    as_json = json_messages(run([str(scenario)], tmp_path / "ft3.json.mcap"))
    as_protobuf = protobuf_messages(run([str(scenario), "--encoding", "protobuf"], tmp_path / "ft3.pb.mcap"))
    assert len(as_json) == len(as_protobuf) >= 11
    with (tmp_path / "ft3.pb.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    (schema,) = [s for s in summary.schemas.values() if s.name == "fmi.Feedthrough"]
    (message,) = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file[0].message_type
    types = {f.json_name: f.type for f in message.field}
    T = descriptor_pb2.FieldDescriptorProto
    assert types["Float32_continuous_output"] == T.TYPE_FLOAT
    assert types["Int8_output"] == T.TYPE_INT32
    assert types["UInt16_output"] == T.TYPE_UINT32
    assert types["Int64_output"] == T.TYPE_INT64
    assert types["UInt64_output"] == T.TYPE_UINT64
    assert types["Binary_output"] == T.TYPE_BYTES
    assert types["Enumeration_output"] == T.TYPE_INT64
    for (jt, jtime, jseq, j), (pt, ptime, pseq, p) in zip(as_json, as_protobuf):
        assert (jt, jtime, jseq) == (pt, ptime, pseq)
        if jt == "/log":
            assert j == p
            continue
        assert set(j) == set(p)
        for name, value in j.items():
            kind = types[name]
            got = p[name]
            if kind in (T.TYPE_INT64, T.TYPE_UINT64):
                got = int(got)  # protobuf's JSON form writes 64-bit integers as text
            elif kind == T.TYPE_BYTES:
                got = base64.b64decode(got).hex()
            elif kind == T.TYPE_FLOAT:
                got, value = np.float32(got), np.float32(value)
            assert got == value, f"{name} at {jtime}: protobuf {p[name]!r}, JSON {value!r}"
    last = as_json[-1][3] if as_json[-1][0] != "/log" else as_json[-2][3]
    assert last["UInt64_output"] == 18446744073709551615
    assert last["Int64_output"] == -9223372036854775807
    assert last["Binary_output"] == "00ff10"
