"""`stancekit simulate --live`: a Foxglove WebSocket client (protocol foxglove.websocket.v1, the
`websockets` package) connects, subscribes to every advertised channel and receives the run while
it goes; what it receives is checked against the MCAP log the same run writes."""

from __future__ import annotations

import base64
import json
import os
import pathlib
import re
import shutil
import struct
import subprocess
import threading
import time
from collections import defaultdict

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml"


def log_messages(path):
    """{topic: [(log time ns, bytes)]} and {topic: (schema name, encoding, schema bytes)}."""
    from mcap.reader import make_reader

    messages, schemas = defaultdict(list), {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            messages[channel.topic].append((message.log_time, bytes(message.data)))
            schemas[channel.topic] = (schema.name, schema.encoding, bytes(schema.data))
    return messages, schemas


def test_a_live_client_receives_the_same_channels_and_messages_as_the_log(tmp_path):
    from websockets.sync.client import connect

    cli = os.environ.get("STANCEKIT_CLI") or shutil.which("stancekit")
    if not cli:
        pytest.skip("no stancekit program (set STANCEKIT_CLI)")
    out = tmp_path / "run.mcap"
    # Port 0: a free one, printed; twice real time keeps the test short.
    cmd = [cli, "simulate", str(SCENARIO), "-o", str(out), "--live", "--live-port", "0"]
    proc = subprocess.Popen(cmd + ["--live-rate", "2"], stderr=subprocess.PIPE, text=True)
    try:
        url = None
        for line in proc.stderr:
            m = re.search(r"serving (ws://\S+)", line)
            if m:
                url = m.group(1)
                break
        assert url, "simulate --live printed no address"
        # The rest of stderr is drained by a thread so the program never blocks on it.
        rest = []
        threading.Thread(target=lambda: rest.extend(proc.stderr), daemon=True).start()

        received = defaultdict(list)
        with connect(url, subprotocols=["foxglove.sdk.v1"], open_timeout=60) as ws:
            assert ws.subprotocol == "foxglove.sdk.v1"
            info = json.loads(ws.recv(timeout=60))
            assert info["op"] == "serverInfo"
            advertise = json.loads(ws.recv(timeout=60))
            assert advertise["op"] == "advertise"
            channels = {c["id"]: c for c in advertise["channels"]}
            ws.send(
                json.dumps(
                    {
                        "op": "subscribe",
                        "subscriptions": [
                            {"id": k, "channelId": cid} for k, cid in enumerate(channels)
                        ],
                    }
                )
            )
            topic_of = {k: channels[cid]["topic"] for k, cid in enumerate(channels)}
            last_kappa = None
            deadline = time.monotonic() + 600
            while True:
                # The log is written (atomically) when the run ends; then read until its last
                # period has arrived.
                if last_kappa is None and out.exists():
                    last_kappa = log_messages(out)[0]["/stancekit/kappa"][-1][0]
                kappa = received["/stancekit/kappa"]
                if last_kappa is not None and kappa and kappa[-1][0] >= last_kappa:
                    break
                assert time.monotonic() < deadline, "the run's last period never arrived"
                try:
                    data = ws.recv(timeout=1)
                except TimeoutError:
                    continue
                if isinstance(data, str):
                    continue  # status messages
                assert data[0] == 1, "only Message Data (opcode 1) is expected"
                sub, ns = struct.unpack_from("<IQ", data, 1)
                received[topic_of[sub]].append((ns, bytes(data[13:])))
        assert proc.wait(timeout=60) == 0, "".join(rest)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()

    logged, schemas = log_messages(out)
    # The same channels with the same schemas (protobuf, schema as a FileDescriptorSet).
    advertised = {c["topic"]: c for c in channels.values()}
    assert set(advertised) == set(schemas)
    for topic, c in advertised.items():
        name, encoding, data = schemas[topic]
        assert c["encoding"] == "protobuf"
        assert (c["schemaName"], c.get("schemaEncoding", "protobuf")) == (name, encoding)
        assert base64.b64decode(c["schema"]) == data, topic
    # Every channel arrives; every period's numbers are exactly the log's.
    for topic in advertised:
        assert received[topic], f"nothing received on {topic}"
    for topic in [
        "/stancekit/joint_states",
        "/stancekit/com",
        "/stancekit/contact_forces",
        "/stancekit/kappa",
        "/stancekit/polygon",
        "/view/forces",
        "/view/com",
        "/view/polygon",
        "/stancekit/events",
    ]:
        assert received[topic] == logged[topic], topic
    # The link frames each period too; the fixed frames, the robot and the environment are sent
    # again every simulated second (7 s here) for a viewer that connects late.
    resent = len(received["/view/robot"]) - 1
    assert resent >= 6
    assert len(received["/view/environment"]) == resent + 1
    tf = set(received["/tf"])
    assert all(m in tf for m in logged["/tf"])
    assert len(received["/tf"]) == len(logged["/tf"]) + resent


def test_a_live_view_that_cannot_be_served_is_a_clear_error_and_writes_nothing(tmp_path):
    import socket

    cli = os.environ.get("STANCEKIT_CLI") or shutil.which("stancekit")
    if not cli:
        pytest.skip("no stancekit program (set STANCEKIT_CLI)")
    out = tmp_path / "run.mcap"
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        for flags, says in [
            (["--live-port", str(port)], f"live view on 127.0.0.1:{port}"),
            (["--live-port", "0", "--live-rate", "nan"], "rate: NaN"),
        ]:
            cmd = [cli, "simulate", str(SCENARIO), "-o", str(out), "--live", *flags]
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            assert r.returncode == 2 and says in r.stderr, r.stderr
            assert not out.exists()
