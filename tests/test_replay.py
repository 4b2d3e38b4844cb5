"""Replay log: readable MCAP, Foxglove messages valid against Foxglove's published schemas,
one message per plant step per channel."""

import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from neuroevo import foxglove as fx
from neuroevo.episode_trace import episode_trace, synthetic_trace
from neuroevo.mcap_json import read_json_mcap
from neuroevo.replay import (STEP_TOPICS, TOPIC_JOINT, TOPIC_SCENE, TOPIC_TF, TOPIC_UNITS,
                             write_replay_mcap)

SHARED = Path("/work/shared/foxglove-schemas")


def _geom(obstacle=True):
    return fx.LimbGeometry(0.025, 0.2, 0.025, 0.275, 0.01, 1.0 if obstacle else None, 0.3,
                           (6.3, 6.3), 1)


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "replay.mcap"
    traces = [episode_trace(synthetic_trace(120, seed=s)) for s in range(2)]
    traces[1]["contact"][50:60] = 0.2  # touching the obstacle for a while
    counts = write_replay_mcap(path, traces, _geom(), {"generation": "3"})
    return path, traces, counts, read_json_mcap(path)


@pytest.mark.parametrize("name", ["foxglove.FrameTransform", "foxglove.SceneUpdate"])
def test_package_schemas_are_foxgloves(name):
    fname = name.split(".")[1] + ".json"
    ours = fx.load_schema(name)
    assert ours["title"] == name
    if SHARED.exists():  # byte-identical to the published copy, where it is at hand
        assert (SHARED / fname).read_text() == (Path(fx.__file__).parent / "schemas" / fname).read_text()


def test_one_message_per_step_per_channel(replay):
    path, traces, counts, c = replay
    n = sum(len(t["theta"]) for t in traces)
    assert counts == {t: n for t in STEP_TOPICS}
    for t in STEP_TOPICS:
        assert len(c.by_topic(t)) == n, t
    assert c.finished and c.problem is None
    assert dict(c.metadata)["replay"] == {"generation": "3"}


def test_schema_names_and_foxglove_messages_validate(replay):
    _, _, _, c = replay
    assert c.topics[TOPIC_TF] == "foxglove.FrameTransform"
    assert c.topics[TOPIC_SCENE] == "foxglove.SceneUpdate"
    tf_schema = json.loads((SHARED / "FrameTransform.json").read_text()) if SHARED.exists() \
        else fx.load_schema("foxglove.FrameTransform")
    sc_schema = json.loads((SHARED / "SceneUpdate.json").read_text()) if SHARED.exists() \
        else fx.load_schema("foxglove.SceneUpdate")
    assert c.schemas["foxglove.FrameTransform"] == tf_schema
    tf_v = jsonschema.Draft202012Validator(tf_schema)
    sc_v = jsonschema.Draft202012Validator(sc_schema)
    for m in c.by_topic(TOPIC_TF):
        tf_v.validate(m.data)
    for m in c.by_topic(TOPIC_SCENE):
        sc_v.validate(m.data)
    # and every neuroevo channel's messages validate against the schema the file carries
    for topic in STEP_TOPICS:
        v = jsonschema.Draft202012Validator(c.schemas[c.topics[topic]])
        for m in c.by_topic(topic)[::7]:
            v.validate(m.data)


def test_log_time_is_episode_time(replay):
    _, traces, _, c = replay
    joint = c.by_topic(TOPIC_JOINT)
    n0 = len(traces[0]["theta"])
    dt_ns = round(traces[0]["dt_s"] * 1e9)
    assert [m.log_time for m in joint[:n0]] == [(k + 1) * dt_ns for k in range(n0)]
    times = [m.log_time for m in joint]
    assert times == sorted(times) and len(set(times)) == len(times)
    assert joint[n0].data["episode"] == 1
    assert joint[n0].data["t_s"] == pytest.approx(traces[1]["dt_s"])
    for m in c.by_topic(TOPIC_TF)[:5] + c.by_topic(TOPIC_SCENE)[:5]:
        ts = m.data.get("timestamp") or m.data["entities"][0]["timestamp"]
        assert ts["sec"] * 10**9 + ts["nsec"] == m.log_time


def test_values_match_trace(replay):
    _, traces, _, c = replay
    tr = traces[0]
    joint = c.by_topic(TOPIC_JOINT)
    assert [m.data["theta_rad"] for m in joint[:len(tr["theta"])]] == tr["theta"].tolist()
    units = c.by_topic(TOPIC_UNITS)[10].data
    assert units["names"] == tr["unit_names"] and units["types"][:5] == ["S"] * 5
    assert units["c0_gf"] == tr["c0"][10].tolist()
    assert units["pulse"] == tr["pulses"][10].tolist()


def test_frame_transform_puts_the_limb_where_theta_says():
    # limb +x axis must map to u(theta) = (sin theta, 0, cos theta)
    for theta in (0.1, 1.0, math.pi / 2, 2.5, 3.1):
        q = fx.limb_transform(theta, 0)["rotation"]
        x, y, z, w = q["x"], q["y"], q["z"], q["w"]
        # rotate (1, 0, 0) by the unit quaternion
        rx = 1 - 2 * (y * y + z * z)
        ry = 2 * (x * y + w * z)
        rz = 2 * (x * z - w * y)
        assert (rx, ry, rz) == pytest.approx((math.sin(theta), 0.0, math.cos(theta)), abs=1e-12)


def test_scene_muscle_lengths_are_the_seeds_geometry():
    g = _geom(obstacle=False)
    for theta in (0.3, 1.2, 2.8):
        scene = fx.limb_scene(g, theta, (1.0, 2.0), 0.0, 5)
        muscles = next(e for e in scene["entities"] if e["id"] == "muscles")["lines"]
        lens = [math.dist(*[(p["x"], p["y"], p["z"]) for p in ln["points"]]) for ln in muscles]
        # seed (3c), (3d) with (3a), (3b)
        rho1 = (g.L2_m - g.L1_m) / (g.L2_m + g.L1_m)
        rho3 = (g.L2_m - g.L3_m) / (g.L2_m + g.L3_m)
        phi = (math.pi - theta) / 2 + math.atan(rho1 * math.tan((math.pi - theta) / 2))
        psi = theta / 2 + math.atan(rho3 * math.tan(theta / 2))
        assert lens[0] == pytest.approx(g.L2_m * math.sin(theta) / math.sin(phi), rel=1e-12)
        assert lens[1] == pytest.approx(g.L2_m * math.sin(math.pi - theta) / math.sin(psi), rel=1e-12)
        assert all(e["id"] != "obstacle" for e in scene["entities"])


def test_diverged_episode_still_writes_valid_messages(tmp_path):
    tr = episode_trace(synthetic_trace(20))
    tr["theta"][10:] = np.nan
    tr["force"][12:] = np.inf
    write_replay_mcap(tmp_path / "r.mcap", [tr], _geom())
    c = read_json_mcap(tmp_path / "r.mcap")
    assert c.by_topic(TOPIC_JOINT)[15].data["theta_rad"] is None
    sc_v = jsonschema.Draft202012Validator(fx.load_schema("foxglove.SceneUpdate"))
    for m in c.by_topic(TOPIC_SCENE):
        sc_v.validate(m.data)


def test_standard_reader_opens_replay(replay):
    from mcap.reader import make_reader
    path = replay[0]
    with open(path, "rb") as fh:
        r = make_reader(fh)
        s = r.get_summary()
        assert {ch.topic for ch in s.channels.values()} == set(STEP_TOPICS)
        assert s.statistics.message_count == sum(replay[2].values())
