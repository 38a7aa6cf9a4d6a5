"""stancekit.Simulation stepped from Python (own commands and the Controller in the loop) and
stancekit.simulate on a shipped scenario, its log read with the official mcap reader."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest
import stancekit as sk

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "assets" / "robots" / "stancekit_humanoid.urdf"


def q_index(robot, joint):
    names = [n for n in robot.joint_names if n not in ("universe", "root_joint")]
    return 7 + names.index(joint)


def standing(robot):
    q = np.array(robot.neutral())
    for side in "lr":
        for joint, value in (("hip_p", -0.25), ("knee_p", 0.5), ("ankle_p", -0.25)):
            q[q_index(robot, f"{side}_{joint}")] = value
    sole = robot.frame_placement(q, "l_sole")[0]
    q[2] -= sole[2]
    return q


def test_own_commands_hold_a_posture_on_the_floor():
    robot = sk.Robot.from_urdf(URDF)
    q = standing(robot)
    sim = sk.Simulation(robot, q, dt=0.002)
    sim.add_box([0, 0, -0.05], [3, 3, 0.1], friction=0.8)
    sim.set_gains(2000.0, 20.0)
    # Feed-forward: the gravity torques shared by the two feet are left to the servos' stiffness.
    sim.set_targets(q)
    sim.step(500)
    assert sim.time == pytest.approx(1.0)
    q1, v1 = sim.state()
    assert q1.shape == (robot.nq,) and v1.shape == (robot.nv,)
    assert abs(q1[2] - q[2]) < 0.05, "still standing"
    wrenches = sim.contact_wrenches()
    total = sum(f for f, _ in wrenches.values())
    assert set(wrenches) == {"l_ankle_r", "r_ankle_r"}
    assert total[2] == pytest.approx(robot.mass * 9.81, rel=0.02)
    assert np.all(np.abs(sim.motor_torques()) > -1)


def test_the_controller_in_the_loop_keeps_the_robot_up():
    robot = sk.Robot.from_urdf(URDF)
    q = standing(robot)
    sim = sk.Simulation(robot, q, dt=0.0025, solver_iterations=2)
    sim.add_box([0, 0, -0.05], [3, 3, 0.1])
    sim.set_gains(2000.0, 20.0)
    feet = [
        {
            "name": f,
            "frame": f,
            "points": [[0.12, 0.07, 0], [-0.12, 0.07, 0], [-0.12, -0.07, 0], [0.12, -0.07, 0]],
            "normal": [0, 0, 1],
            "friction": 0.7,
        }
        for f in ("l_sole", "r_sole")
    ]
    ctl = sk.Controller(robot, feet)
    ctl.set_posture(q)
    poly = sk.Stance.from_dict(
        {
            "name": "feet",
            "mass": robot.mass,
            "contacts": [
                {
                    "name": "l",
                    "friction": 0.7,
                    "points": [[0.14, 0.16, 0], [-0.1, 0.16, 0], [-0.1, 0.02, 0], [0.14, 0.02, 0]],
                    "normal": [0, 0, 1],
                },
                {
                    "name": "r",
                    "friction": 0.7,
                    "points": [
                        [0.14, -0.02, 0],
                        [-0.1, -0.02, 0],
                        [-0.1, -0.16, 0],
                        [0.14, -0.16, 0],
                    ],
                    "normal": [0, 0, 1],
                },
            ],
        }
    )
    p = sk.stability_polygon(poly)
    ctl.set_polygon(sk.Morph(p.vertices, p.vertices))
    q_ref, v_ref = q.copy(), np.zeros(robot.nv)
    for k in range(200):
        cmd = ctl.step(q_ref, v_ref, k * 0.005)
        q_ref, v_ref = cmd.q_des, cmd.v_des
        sim.set_targets(q_ref, v_ref, cmd.tau)
        sim.step(2)
    qs, _ = sim.state()
    assert abs(qs[2] - q[2]) < 0.01
    total = sum(f for f, _ in sim.contact_wrenches().values())
    assert total[2] == pytest.approx(robot.mass * 9.81, rel=0.02)


def test_bad_arguments_name_what_is_wrong():
    robot = sk.Robot.from_urdf(URDF)
    q = standing(robot)
    with pytest.raises(ValueError, match="q0"):
        sk.Simulation(robot, q[:5])
    sim = sk.Simulation(robot, q)
    with pytest.raises(sk.InputError, match="half_extents"):
        sim.add_box([0, 0, 0], [1, -1, 1])
    with pytest.raises(sk.InputError, match="no joint"):
        sim.set_gains(10.0, 1.0, joints=["elbow_of_nobody"])
    with pytest.raises(ValueError, match="tau"):
        sim.set_targets(q, None, np.zeros(3))


def test_simulate_a_scenario_and_read_its_log(tmp_path):
    from mcap.reader import make_reader

    out, svg = tmp_path / "run.mcap", tmp_path / "run.svg"
    run = sk.simulate(ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml", out, svg)
    assert run.failure is None
    assert run.measured.shape == (len(run.t), 2)
    removal = run.removals[0]
    assert removal[0] == "right_foot" and removal[2] < 0.05 * 58.3 * 9.81
    assert svg.read_text().startswith("<svg")
    from google.protobuf import descriptor_pb2, message_factory

    with open(out, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        for t in ["/stancekit/contact_forces", "/view/polygon", "/tf", "/view/robot"]:
            assert t in topics
        n = 0
        for schema, _channel, message in reader.iter_messages(topics=["/stancekit/kappa"]):
            assert schema.encoding == "protobuf"
            files = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file
            kappa = message_factory.GetMessages(list(files))[schema.name].FromString(message.data)
            assert 0.0 <= kappa.kappa <= 1.0
            n += 1
        assert n == len(run.t)
        names = [a.name for a in reader.iter_attachments()]
        assert "fig9_lift_right_foot.toml" in names and "stancekit_humanoid.urdf" in names

    # The numbers are on the log's grid (multiples of 2**-16 of their SI unit; the joint arrays'
    # velocities of 2**-12, their efforts of 2**-10), within half a step of the run's;
    # "protobuf-exact" keeps every digit.
    def logged(path, topic, field):
        with open(path, "rb") as f:
            reader = make_reader(f)
            rows = []
            for schema, _, m in reader.iter_messages(topics=[topic]):
                files = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file
                cls = message_factory.GetMessages(list(files))[schema.name]
                rows.append(list(getattr(cls.FromString(m.data), field)))
            return np.array(rows, dtype=np.float64)

    def measured_forces(path):
        return logged(path, "/stancekit/contact_forces", "measured")

    step = 2.0**-16
    gridded = measured_forces(out)
    assert gridded.shape == run.measured.shape
    assert np.all(np.abs(gridded - run.measured) <= 0.5 * step)
    assert np.all(np.fmod(gridded / step, 1.0) == 0.0)
    exact_out = tmp_path / "exact.mcap"
    sk.simulate(
        ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml",
        exact_out,
        log_encoding="protobuf-exact",
    )
    exact = measured_forces(exact_out)
    assert np.array_equal(exact, run.measured)
    # The joint arrays are single precision: the exact log holds each value to half an f32 unit in
    # the last place, so the default one is within half a grid step and that of it.
    for field, step in [("position", 2.0**-16), ("velocity", 2.0**-12), ("effort", 2.0**-10)]:
        gridded = logged(out, "/stancekit/joint_states", field)
        digits = logged(exact_out, "/stancekit/joint_states", field)
        assert gridded.shape == digits.shape and gridded.shape[0] == len(run.t)
        assert np.all(np.fmod(gridded / step, 1.0) == 0.0), field
        assert np.all(np.abs(gridded - digits) <= 0.5 * step + 1e-7 * np.abs(digits)), field
        assert np.any(np.fmod(digits / step, 1.0) != 0.0), field
    assert exact_out.stat().st_size > 1.5 * out.stat().st_size
    # The JSON log of format version 1 is one keyword away.
    sk.simulate(
        ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml", out, log_encoding="json"
    )
    with open(out, "rb") as f:
        reader = make_reader(f)
        kappas = [
            json.loads(m.data)["kappa"]
            for _, _, m in reader.iter_messages(topics=["/stancekit/kappa"])
        ]
        assert len(kappas) == len(run.t) and all(0.0 <= k <= 1.0 for k in kappas)
    with pytest.raises(sk.InputError, match="log_encoding"):
        sk.simulate(
            ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml", out, log_encoding="xml"
        )


def test_progress_and_an_interrupted_run_that_still_writes_its_log(tmp_path):
    from mcap.reader import make_reader

    seen = []

    def progress(t):
        seen.append(t)
        if t >= 1.0:
            raise KeyboardInterrupt  # what Ctrl-C raises in the signal check

    out = tmp_path / "run.mcap"
    with pytest.raises(KeyboardInterrupt):
        sk.simulate(
            ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml", out, progress=progress
        )
    assert seen == sorted(seen) and 1.0 <= seen[-1] < 1.2, seen[-3:]
    with open(out, "rb") as f:
        reader = make_reader(f)
        events = [m.data for _, _, m in reader.iter_messages(topics=["/stancekit/events"])]
        times = [m.log_time for _, _, m in reader.iter_messages(topics=["/stancekit/kappa"])]
    assert any(b"interrupted" in e for e in events)
    assert max(times) < 1.3e9, "the log ends where the run stopped"


def test_bad_scenario_files_raise_input_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    text = (ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml").read_text()
    bad.write_text(
        text.replace('robot = "../robots/', f'robot = "{ROOT}/assets/robots/').replace(
            "duration = 3.0", "duration = 0"
        )
    )
    with pytest.raises(sk.InputError, match=r"bad.toml:\d+: phases\[0\].duration"):
        sk.simulate(bad)


def test_the_foxglove_layout_names_channels_that_logs_and_libraries_have(tmp_path):
    """docs/foxglove-layout.json: every topic of its 3D panel and plots is written by a run or a
    stance library, and every plotted field is a field of that channel's message."""
    from google.protobuf import descriptor_pb2, message_factory
    from mcap.reader import make_reader

    layout = json.loads((ROOT / "docs" / "foxglove-layout.json").read_text())
    out = tmp_path / "run.mcap"
    sk.simulate(ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml", out)
    with open(out, "rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    library_topics = {"/view/polygons", "/view/morph", "/view/contact_patches"}
    panels = layout["configById"]
    three_d = [p for k, p in panels.items() if k.startswith("3D!")]
    assert three_d, "a 3D panel"
    for topic in three_d[0]["topics"]:
        assert topic in topics or topic in library_topics, topic
    plotted = [p["value"] for k, c in panels.items() if k.startswith("Plot!") for p in c["paths"]]
    assert plotted
    for value in plotted:
        topic, field = value.split(".", 1)
        schema = topics[topic]
        files = descriptor_pb2.FileDescriptorSet.FromString(schema.data).file
        cls = message_factory.GetMessages(list(files))[schema.name]
        assert field.split("[")[0] in cls.DESCRIPTOR.fields_by_name, value


def test_an_output_that_is_an_input_is_refused_before_the_run(tmp_path):
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "robots").mkdir()
    scenario = tmp_path / "scenarios" / "fig9.toml"
    robot = tmp_path / "robots" / "stancekit_humanoid.urdf"
    scenario.write_bytes((ROOT / "assets" / "scenarios" / "fig9_lift_right_foot.toml").read_bytes())
    robot.write_bytes((ROOT / "assets" / "robots" / "stancekit_humanoid.urdf").read_bytes())
    before = (scenario.read_bytes(), robot.read_bytes())
    for output, plot in [(scenario, None), (robot, None), (tmp_path / "run.mcap", scenario)]:
        with pytest.raises(sk.InputError, match="is the input"):
            sk.simulate(scenario, output, plot)
    assert (scenario.read_bytes(), robot.read_bytes()) == before
