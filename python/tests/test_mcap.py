import json
import os

import numpy as np
import pytest
from mcap.reader import make_reader

import rps3

SERIES = {
    "/pose/desired": ("pose_desired", ("z", "alpha", "beta")),
    "/pose/actual": ("pose_actual", ("z", "alpha", "beta")),
    "/legs/reference": ("lengths_reference", ("leg1", "leg2", "leg3")),
    "/legs/measured": ("lengths", ("leg1", "leg2", "leg3")),
    "/command": ("command", ("leg1", "leg2", "leg3")),
    "/error/tracking": ("tracking_error", ("z", "alpha", "beta")),
    "/error/contour": ("contour_error", ("z", "alpha", "beta")),
    "/error/leg_position": ("leg_position_error", ("leg1", "leg2", "leg3")),
    "/error/leg_contour": ("leg_contour_error", ("leg1", "leg2", "leg3")),
    "/error/path": ("path_error", ("z", "alpha", "beta")),
}


def read(path):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        messages = {}
        for schema, channel, message in reader.iter_messages():
            messages.setdefault(channel.topic, []).append((schema, message.log_time, json.loads(message.data)))
    return summary, meta, messages


@pytest.mark.parametrize("controller", ["ccpm", "fc_ccs", "hybrid"])
def test_logged_series_equal_the_run_arrays(tmp_path, controller):
    path = tmp_path / f"{controller}.mcap"
    run = rps3.simulate("trajectory2", controller, mcap=path, metadata={"note": "test"})
    assert run.mcap_path == str(path)
    summary, meta, messages = read(path)
    n = len(run)
    topics = {c.topic for c in summary.channels.values()}
    assert set(SERIES) | {"/status", "/tf", "/scene"} <= topics
    assert ("/forces" in topics) == (run.forces is not None)
    for topic, (attr, fields) in SERIES.items():
        msgs = messages[topic]
        assert len(msgs) == n, topic
        values = np.array([[m[2][f] for f in fields] for m in msgs])
        np.testing.assert_array_equal(values, getattr(run, attr), err_msg=topic)
        times = np.array([m[1] for m in msgs]) / 1e9
        np.testing.assert_allclose(times, run.t, atol=1e-9)
        assert msgs[0][0].encoding == "jsonschema"
        json.loads(msgs[0][0].data)  # the schema is JSON
    if run.forces is not None:
        forces = np.array([[m[2][f] for f in ("leg1", "leg2", "leg3")] for m in messages["/forces"]])
        np.testing.assert_array_equal(forces, run.forces)
    # Foxglove 3-D scene: transform every cycle, scene updates at 20 Hz.
    tf = messages["/tf"]
    assert len(tf) == n and tf[0][0].name == "foxglove.FrameTransform"
    assert tf[5][2]["parent_frame_id"] == "base" and tf[5][2]["child_frame_id"] == "platform"
    q = tf[100][2]["rotation"]
    assert abs(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2 - 1) < 1e-12
    assert tf[100][2]["translation"]["z"] == pytest.approx(run.pose_actual[100, 0])
    scene = messages["/scene"]
    assert scene[0][0].name == "foxglove.SceneUpdate" and len(scene) == (n - 1) // 5 + 1
    entities = {e["id"]: e for e in scene[0][2]["entities"]}
    assert set(entities) == {"base", "platform", "legs"}
    assert len(entities["legs"]["cylinders"]) == 6
    # Metadata: machine, controller, gains, trajectory.
    m = meta["rps3"]
    assert m["controller"] == controller and m["trajectory"] == "trajectory2"
    run_meta = json.loads(m["run"])
    assert run_meta["user"] == {"note": "test"} and "gains" in run_meta
    assert json.loads(m["machine"])["platform_mass"] == 1.44


def test_a_faulted_run_leaves_a_valid_file(tmp_path):
    t = np.linspace(0, 2, 201)
    q = np.column_stack([0.27 + 0.03 * t, 0 * t, 0 * t])
    path = tmp_path / "fault.mcap"
    run = rps3.simulate(rps3.Trajectory.from_samples(t, q, name="rising"), "ccs", preset="trajectory2", mcap=path)
    assert run.fault is not None
    _, _, messages = read(path)
    status = messages["/status"]
    assert len(status) == len(run)
    assert status[-1][2]["fault"] is True and status[-1][2]["cause"] == "reference"
    assert not any(s[2]["fault"] for s in status[:-1])


def test_unwritable_path_raises_before_work(tmp_path):
    with pytest.raises(OSError, match="cannot create"):
        rps3.simulate("trajectory2", "ccs", mcap=tmp_path / "missing" / "x.mcap")
    with pytest.raises(TypeError):
        rps3.simulate("trajectory2", "ccs", mcap=3)
