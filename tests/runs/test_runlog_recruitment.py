"""The run log's /generation/recruitment topic: written with its generation, read
back, kept on resume, validated against its schema; a real run logs it for every
generation (the best's metrics on the task and the ramp probe)."""

import math

import jsonschema
import numpy as np
import pytest

from neuroevo.runs.mcap_json import read_json_mcap
from neuroevo.runs.runlog import (RECRUITMENT_SCHEMA, TOPIC_RECRUITMENT, RunLogWriter,
                                  read_generations, runlog_path)

CONFIG = {"seed": 1, "task": {"name": "hold"}}


def _muscle(rho):
    return {"rho": rho, "rho_null_975": 0.73, "concordance": None if rho is None else 0.5,
            "switches_per_s": 0.1, "force_cv": float("nan"),
            "pulse_share": {"S": 0.5, "FR": 0.25, "FF": 0.25},
            "min_c0_ratio": {"S": 1.0, "FR": None, "FF": 0.5},
            "threshold_fraction": [0.0, None, 0.25]}


def _rec(g):
    return {"index": g, "genes_sha256": "0" * 64, "elapsed_s": 0.01,
            "task": {"muscle1": _muscle(0.1 * g), "muscle2": _muscle(None)},
            "probe": None if g % 2 else {"name": "ramp", "muscle1": _muscle(0.5),
                                         "muscle2": _muscle(-0.5)}}


def _gen(g):
    return ({"terms": {"error": [0.1, 0.2]}, "diversity": 0.0, "eval_time_s": 0.1,
             "evaluations": 2 * (g + 1)},
            {"fitness": 0.1, "metrics": {}, "genes": np.arange(3.0) + g})


def test_written_read_and_kept_on_resume(tmp_path):
    w = RunLogWriter(tmp_path, CONFIG)
    for g in range(3):
        w.write_generation(g, *_gen(g), recruitment=_rec(g) if g != 1 else None)
    w.close()
    gens = read_generations(tmp_path)
    assert "recruitment" not in gens[1]                 # not logged: no key
    r0 = gens[0]["recruitment"]
    assert r0["generation"] == 0 and r0["task"]["muscle1"]["rho"] == 0.0
    assert r0["probe"]["name"] == "ramp" and r0["probe"]["muscle2"]["rho"] == -0.5
    assert math.isnan(r0["task"]["muscle1"]["force_cv"])   # non-finite survives
    assert gens[2]["recruitment"]["task"]["muscle1"]["rho"] == pytest.approx(0.2)
    c = read_json_mcap(runlog_path(tmp_path))
    assert c.schemas["neuroevo.GenerationRecruitment"] == RECRUITMENT_SCHEMA
    assert len(c.by_topic(TOPIC_RECRUITMENT)) == 2
    # resume from generation 0: the later generations' records are dropped, generation 0's kept
    w = RunLogWriter(tmp_path, CONFIG, resume=True, keep_up_to=0)
    w.write_generation(1, *_gen(1), recruitment=_rec(7))
    w.close()
    gens = read_generations(tmp_path)
    assert [g["generation"] for g in gens] == [0, 1]
    assert gens[0]["recruitment"]["task"]["muscle1"]["rho"] == 0.0
    assert gens[1]["recruitment"]["index"] == 7


def test_schema_refuses_a_bad_message(tmp_path):
    w = RunLogWriter(tmp_path, CONFIG)
    bad = _rec(0)
    del bad["task"]["muscle1"]["rho"]
    with pytest.raises(ValueError, match="recruitment of generation 0"):
        w.write_generation(0, *_gen(0), recruitment=bad)
    bad = _rec(0)
    bad["task"]["muscle2"]["pulse_share"]["S"] = "much"
    with pytest.raises(ValueError):
        w.write_generation(0, *_gen(0), recruitment=bad)
    # a part equal to one that passed is not walked again, but everything else still is
    w.write_generation(0, *_gen(0), recruitment=_rec(0))
    again = _rec(0)
    again["index"] = "seven"                     # the same parts, a bad field beside them
    with pytest.raises(ValueError, match="recruitment of generation 2"):
        w.write_generation(2, *_gen(2), recruitment=again)
    changed = _rec(0)
    changed["probe"]["muscle1"]["rho"] = "high"  # a part that differs is checked
    with pytest.raises(ValueError, match="recruitment of generation 2"):
        w.write_generation(2, *_gen(2), recruitment=changed)
    w.write_generation(2, *_gen(2), recruitment=_rec(0))
    w.close()


TINY = """
name: tiny-recruitment-log
seed: 2
population: 6
generations: 3
task: {name: hold, episodes: 2, duration_s: 1.0, settle_s: 0.2}
encoding: {name: direct, params: {n_inter: 4}}
"""


def test_a_run_logs_every_generations_best(tmp_path, monkeypatch):
    from neuroevo.runs.recruitment_log import ENV_VAR
    from neuroevo.config import load_experiment
    from neuroevo.runs.run import start_run
    monkeypatch.setenv(ENV_VAR, "both")
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    start_run(load_experiment(exp), tmp_path / "run", progress=False)
    gens = read_generations(tmp_path / "run")
    validator = jsonschema.Draft202012Validator(RECRUITMENT_SCHEMA)
    for g in gens:
        r = g["recruitment"]
        assert r["generation"] == g["generation"] and r["index"] == g["best"]["index"]
        assert r["genes_sha256"] == g["best"]["genes_sha256"]
        assert r["probe"]["name"] == "ramp"
        for m in ("muscle1", "muscle2"):
            assert len(r["task"][m]["threshold_fraction"]) == 8
        assert not list(validator.iter_errors(_jsonable(r)))
    # the same figures as analyze_run of that generation's best
    from neuroevo.analysis.analyze import analyze_run
    a = analyze_run(tmp_path / "run", generation=gens[-1]["generation"])
    for part in ("task", "probe"):
        for m in ("muscle1", "muscle2"):
            for k in ("rho", "concordance", "switches_per_s", "pulse_share", "min_c0_ratio"):
                assert gens[-1]["recruitment"][part][m][k] == a[part][m][k], (part, m, k)
    # the default: the probe only, the same figures
    monkeypatch.delenv(ENV_VAR, raising=False)
    start_run(load_experiment(exp), tmp_path / "default", progress=False)
    dflt = read_generations(tmp_path / "default")
    assert all(g["recruitment"]["task"] is None for g in dflt)
    assert [g["recruitment"]["probe"] for g in dflt] == [g["recruitment"]["probe"] for g in gens]
    # switched off: no records
    monkeypatch.setenv(ENV_VAR, "0")
    start_run(load_experiment(exp), tmp_path / "off", progress=False)
    assert all("recruitment" not in g for g in read_generations(tmp_path / "off"))


def _jsonable(x):
    if isinstance(x, float) and not math.isfinite(x):
        return "NaN"
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_jsonable(v) for v in x]
    return x


def test_traced_episodes_same_bits_with_either_kernel(monkeypatch):
    """The run log's traced episodes run on evaluate's kernel (lockstep by default); the
    per-pair reference kernel records the same trace, bit for bit, on a noisy hold task."""
    import genomes
    from plant import PlantParams
    from neuroevo.runs.recruitment_log import traced_episodes
    from neuroevo.sim.tasks import HoldTask
    enc = genomes.make_encoding("direct", n_inter=4)
    g = enc.random_genomes(np.random.default_rng(3), 1)[0]
    task = HoldTask(episodes=2, duration_s=0.5, settle_s=0.1, encoder_noise_sigma=0.1)
    out = {}
    for kern in ("lockstep", "pair"):
        monkeypatch.setenv("NEUROEVO_KERNEL", kern)
        out[kern] = traced_episodes(g, enc, task, PlantParams(), 4, 1, 2)
    assert len(out["pair"]) == 2
    for a, b in zip(out["lockstep"], out["pair"]):
        assert a.keys() == b.keys()
        for k in a:
            if isinstance(a[k], np.ndarray):
                assert np.array_equal(a[k], b[k], equal_nan=True), k
            else:
                assert a[k] == b[k], k
