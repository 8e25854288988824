"""`cosim run --out` into a FIFO, read by another process's reader while it is written,
and the Foxglove layout of the repository checked against the topics and fields of a
real run (the README's Foxglove steps import that layout)."""

from __future__ import annotations

import io
import json
import os
import threading

from mcap.reader import make_reader

from fmu_support import CONTROLLER_FMU, PLANT_FMU, REPO_ROOT, require_file, run_cosim

LAYOUT = REPO_ROOT / "foxglove" / "cosim-layout.json"


def messages_by_topic(data: bytes) -> dict[str, list[dict]]:
    """Every message of an MCAP, decoded from JSON, by topic (CRCs validated)."""
    reader = make_reader(io.BytesIO(data), validate_crcs=True)
    assert reader.get_summary() is not None, "no summary section: the file is not whole"
    topics: dict[str, list[dict]] = {}
    for _schema, channel, message in reader.iter_messages(log_time_order=True):
        topics.setdefault(channel.topic, []).append(json.loads(message.data))
    return topics


def test_a_fifo_reader_gets_a_whole_mcap(tmp_path):
    require_file(PLANT_FMU)
    require_file(CONTROLLER_FMU)
    fifo = tmp_path / "stream.mcap"
    os.mkfifo(fifo)
    received: dict[str, bytes] = {}

    def read():
        with open(fifo, "rb") as f:
            received["data"] = f.read()

    reader = threading.Thread(target=read)
    reader.start()
    proc = run_cosim(["run", "--stop-time", "1", "--out", str(fifo)])
    reader.join(timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert not reader.is_alive(), "the reader never saw the end of the stream"
    assert fifo.is_fifo(), "the FIFO was replaced"
    topics = messages_by_topic(received["data"])
    assert len(topics["/plant"]) == 51
    assert len(topics["/controller"]) == 51
    assert topics["/plant"][0]["theta"] == 1.0


def panel_ids(node) -> list[str]:
    """The panels a layout tree places, in order."""
    if isinstance(node, str):
        return [node]
    return panel_ids(node["first"]) + panel_ids(node["second"])


def test_the_foxglove_layout_shows_what_a_run_records(tmp_path):
    require_file(PLANT_FMU)
    require_file(CONTROLLER_FMU)
    layout = json.loads(LAYOUT.read_text())
    placed = panel_ids(layout["layout"])
    assert sorted(placed) == sorted(layout["configById"]), "a panel is configured but not placed"
    out = tmp_path / "run.mcap"
    proc = run_cosim(["run", "--stop-time", "1", "--out", str(out)])
    assert proc.returncode == 0, proc.stderr
    topics = messages_by_topic(out.read_bytes())
    kinds: dict[str, list[str]] = {}
    for panel_id, config in layout["configById"].items():
        kind = panel_id.split("!")[0]
        kinds.setdefault(kind, []).append(panel_id)
        if kind == "Plot":
            for path in config["paths"]:
                topic, field = path["value"].rsplit(".", 1)
                assert topic in topics, f"{panel_id}: no topic {topic} in {sorted(topics)}"
                values = [m[field] for m in topics[topic]]
                assert all(isinstance(v, float) for v in values), f"{panel_id}: {field}"
        elif kind == "RawMessages":
            assert config["topicPath"] in topics, f"{panel_id}: {config['topicPath']}"
    plotted = {p["value"] for i in kinds["Plot"] for p in layout["configById"][i]["paths"]}
    assert {"/plant.theta", "/plant.z", "/controller.u"} <= plotted
    raw = {layout["configById"][i]["topicPath"] for i in kinds["RawMessages"]}
    assert raw == {"/plant", "/controller"}
    # The Log panel reads the foxglove.Log messages of /log.
    assert len(kinds["RosOut"]) == 1
    reader = make_reader(io.BytesIO(out.read_bytes()))
    summary = reader.get_summary()
    log = [c for c in summary.channels.values() if c.topic == "/log"]
    assert log and summary.schemas[log[0].schema_id].name == "foxglove.Log"
