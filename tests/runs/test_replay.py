"""Replay log: readable MCAP, Foxglove messages valid against Foxglove's published schemas,
one message per plant step per channel."""

import json
import math
from pathlib import Path

import jsonschema
import numpy as np
import pytest

from neuroevo.view import foxglove as fx
from neuroevo.sim.episode_trace import episode_trace, synthetic_trace
from neuroevo.runs.mcap_json import read_json_mcap
from neuroevo.runs.replay_log import (STEP_TOPICS, TOPIC_JOINT, TOPIC_SCENE, TOPIC_TF, TOPIC_UNITS,
                                 write_replay_mcap)

#: sha256 of Foxglove's published JSON schemas (foxglove/schemas, schemas/jsonschema), the
#: files vendored in neuroevo/view/schemas; checked byte for byte against the published copy
#: on 2026-12-15.  The test needs nothing outside the repository.
FOXGLOVE_SHA256 = {
    "FrameTransform.json": "2e69a6dede05bd8f860ac8492cb482c01ced5038281b7e8909648dab2f203c7a",
    "SceneUpdate.json": "d06db9b671fee79f44bade5853a76e4ac3dce1902b6f619a241c802b7d06d138",
}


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


@pytest.mark.parametrize("name, required", [
    ("foxglove.FrameTransform", {"timestamp", "parent_frame_id", "child_frame_id", "translation",
                                 "rotation"}),
    ("foxglove.SceneUpdate", {"deletions", "entities"})])
def test_package_schemas_are_foxgloves(name, required):
    import hashlib
    fname = name.split(".")[1] + ".json"
    raw = (Path(fx.__file__).parent / "schemas" / fname).read_bytes()
    assert hashlib.sha256(raw).hexdigest() == FOXGLOVE_SHA256[fname]     # the published bytes
    ours = fx.load_schema(name)
    assert ours == json.loads(raw) and ours["title"] == name
    assert required <= set(ours["properties"])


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
    tf_schema = fx.load_schema("foxglove.FrameTransform")      # the published bytes (test above)
    sc_schema = fx.load_schema("foxglove.SceneUpdate")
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


# ----------------------------------------------------------------------------------------
# replay_run on a real run folder made by the generation loop (neuroevo.runs.run.start_run) with a
# stand-in controller: genes are per-unit firing rates, the plant is the real plant.simulate,
# metrics are computed from the trajectory, plus noise keyed by the global individual index.
# ----------------------------------------------------------------------------------------
from typing import NamedTuple  # noqa: E402


class _Metrics(NamedTuple):
    error_rms: np.ndarray
    overshoot: np.ndarray
    desens: np.ndarray
    effort: np.ndarray
    pain: np.ndarray
    contact: np.ndarray
    diverged: np.ndarray

    def as_dict(self):
        return self._asdict()


class _RateEncoding:
    """One gene per motor unit: its pulse rate [pulses per plant step] in [0, 1]."""
    name = "rates"

    def __init__(self, n_mu):
        self.n_genes = n_mu
        self.lower = np.zeros(n_mu)
        self.upper = np.ones(n_mu)

    def to_dict(self):
        return {"n_mu": self.n_genes}

    def random_genomes(self, rng, n):
        return rng.uniform(self.lower, self.upper, size=(n, self.lower.size))


def _simulate(spec, genes, generation, index_offset):
    from neuroevo.sim.tasks import make_task
    from plant import PlantParams, simulate_batch
    task = make_task(dict(spec.task))
    p = PlantParams.from_dict(dict(spec.plant))
    ep = task.make_episodes(spec.seed, generation, p.dt_s)
    n_pop, n_ep, n = genes.shape[0], ep.n_episodes, ep.n_steps
    k = np.arange(n + 1)[:, None]
    pulses = np.empty((n_pop, n_ep, n, p.n_mu), bool)
    for i in range(n_pop):
        fired = np.diff(np.floor(k * genes[i][None, :]), axis=0) > 0  # deterministic rate code
        pulses[i] = fired[None]
    tr = simulate_batch(p, pulses.reshape(n_pop * n_ep, n, p.n_mu),
                        np.tile(ep.theta0, n_pop), np.tile(ep.omega0, n_pop), None)
    theta = tr.theta.reshape(n_pop, n_ep, n)
    err = np.sqrt(np.mean((theta - ep.target[None]) ** 2, axis=2))
    for i in range(n_pop):
        for e in range(n_ep):
            rng = np.random.default_rng(np.random.SeedSequence(
                [spec.seed, generation, index_offset + i, e]))
            err[i, e] += 1e-3 * rng.random()
    c0 = tr.c0.reshape(n_pop, n_ep, n, p.n_mu)
    desens = np.mean(1.0 - c0 / c0[:, :, :1, :], axis=(2, 3))
    effort = pulses.mean(axis=(2, 3))
    pain = tr.sensory.reshape(n_pop, n_ep, n, -1)[..., 10:12].mean(axis=(2, 3)) / 200.0
    zero = np.zeros((n_pop, n_ep))
    m = _Metrics(err, zero.copy(), desens, effort, pain, zero.copy(),
                 ~np.isfinite(theta).all(axis=2))
    return m, tr, pulses


def _plant_evaluator(spec, genes, generation, index_offset, threads):
    return _simulate(spec, genes, generation, index_offset)[0]


def _plant_traced(spec, genes, generation, index_offset):
    m, tr, pulses = _simulate(spec, genes, generation, index_offset)
    # one individual: the trajectory's batch axis is the episode axis
    trace = {k: getattr(tr, k) for k in ("time", "theta", "omega", "length", "velocity", "force",
                                         "c0", "q_c", "t_sec", "sensory", "contact_force")}
    trace["pulses"] = pulses[0]
    return m, trace


@pytest.fixture(scope="module")
def standin_run(tmp_path_factory):
    from neuroevo.config import validate_dict
    from neuroevo.runs.run import start_run
    from plant import PlantParams
    run_dir = tmp_path_factory.mktemp("run") / "r"
    cfg = validate_dict({"name": "replaytest", "seed": 11, "population": 6, "generations": 3,
                         "task": {"name": "hold", "episodes": 2, "duration_s": 0.4,
                                  "settle_s": 0.1, "theta0_jitter_deg": 10.0,
                                  "resample_each_generation": True},
                         "checkpoint": {"interval": 1}})
    start_run(cfg, run_dir, progress=False, encoding=_RateEncoding(PlantParams().n_mu),
              evaluator=_plant_evaluator)
    return run_dir


def test_replay_run_reproduces_logged_fitness_bit_for_bit(standin_run, tmp_path):
    from neuroevo.runs.replay import replay_run
    from neuroevo.runs.runlog import read_generations
    recs = read_generations(standin_run)
    assert [r["generation"] for r in recs] == [0, 1, 2]
    for g in (0, 2):
        res = replay_run(standin_run, generation=g, out=tmp_path / f"g{g}.mcap",
                         traced_evaluator=_plant_traced)
        assert res.generation == g and res.index == recs[g]["best"]["index"]
        assert res.matches and res.fitness == recs[g]["best"]["fitness"]
        assert res.n_episodes == 2 and res.n_steps == 40
        c = read_json_mcap(res.path)
        for t in STEP_TOPICS:
            assert len(c.by_topic(t)) == 2 * 40
        # the replayed theta is the plant's, and the target is the episode's
        j0 = c.by_topic(TOPIC_JOINT)[0].data
        assert j0["target_deg"] == pytest.approx(90.0)
    # deterministic: the same replay again gives the same file, byte for byte
    again = replay_run(standin_run, generation=2, out=tmp_path / "again.mcap",
                       traced_evaluator=_plant_traced)
    assert again.path.read_bytes() == (tmp_path / "g2.mcap").read_bytes()
    # negative control: another global index gives other noise, so another fitness
    from neuroevo.backends import spec_from_config
    from neuroevo.evolution.fitness import score_metrics
    from neuroevo.runs.run import load_run_config
    cfg = load_run_config(standin_run)
    best = recs[2]["best"]
    m, _t = _plant_traced(spec_from_config(cfg), np.array([best["genes"]]), 2, best["index"] + 1)
    assert float(score_metrics(m, cfg.fitness, 1).score[0]) != best["fitness"]


def test_replay_run_default_is_the_runs_best_and_writes_plots(standin_run, tmp_path):
    from neuroevo.runs import checkpoint as ck
    from neuroevo.runs.replay import replay_run
    res = replay_run(standin_run, plots_dir=tmp_path / "plots", traced_evaluator=_plant_traced)
    meta, _a, _p = ck.load_latest(standin_run)
    assert res.genes_sha256 == meta["best_sha256"]
    assert res.matches
    assert res.path == standin_run / "replay.mcap" and res.path.stat().st_size > 0
    assert len(res.plots) == 6 and all(p.stat().st_size > 5000 for p in res.plots)
    md = dict(read_json_mcap(res.path).metadata)["replay"]
    assert md["matches"] == "True" and md["generation"] == str(res.generation)


def test_replay_run_user_errors(standin_run, tmp_path):
    from neuroevo.errors import UserError
    from neuroevo.runs.replay import replay_run
    with pytest.raises(UserError, match="generation: 9 is not in the run log"):
        replay_run(standin_run, generation=9, traced_evaluator=_plant_traced)
    with pytest.raises(UserError, match="not a run folder|no such run folder"):
        replay_run(tmp_path / "nothing", traced_evaluator=_plant_traced)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(UserError, match="cannot write the plots"):
        replay_run(standin_run, out=tmp_path / "r.mcap", plots_dir=blocker / "plots",
                   traced_evaluator=_plant_traced)
    with pytest.raises(UserError, match="cannot write the replay log"):
        replay_run(standin_run, out=blocker / "r.mcap", traced_evaluator=_plant_traced)


def test_replay_of_a_tiny_real_run(tmp_path):
    """The real thing: direct encoding, the fused closed-loop kernel, the generation loop."""
    from neuroevo.config import validate_dict
    from neuroevo.runs.replay import replay_run
    from neuroevo.runs.run import start_run
    from neuroevo.runs.runlog import read_generations
    cfg = validate_dict({"name": "tiny", "seed": 5, "population": 4, "generations": 2,
                         "encoding": {"name": "direct", "params": {"n_inter": 4}},
                         "task": {"name": "hold", "episodes": 2, "duration_s": 0.3, "settle_s": 0.1}})
    run_dir = tmp_path / "run"
    start_run(cfg, run_dir, progress=False)
    recs = read_generations(run_dir)
    res = replay_run(run_dir, generation=1, traced_evaluator=None)
    assert res.matches, res.summary()
    assert res.fitness == recs[1]["best"]["fitness"]
    c = read_json_mcap(res.path)
    for t in STEP_TOPICS:
        assert len(c.by_topic(t)) == 2 * 30, t
    tf_v = jsonschema.Draft202012Validator(fx.load_schema("foxglove.FrameTransform"))
    sc_v = jsonschema.Draft202012Validator(fx.load_schema("foxglove.SceneUpdate"))
    for m in c.by_topic(TOPIC_TF):
        tf_v.validate(m.data)
    for m in c.by_topic(TOPIC_SCENE)[::5]:
        sc_v.validate(m.data)
    assert "equal bit for bit" in res.summary()
