"""Run log: generations survive SIGKILL and truncation; resume logs each generation once."""

import json
import os
import random
import signal
import subprocess
import sys
import textwrap

import math
import numpy as np
import pytest

from neuroevo.errors import UserError
from neuroevo.runs.mcap_json import read_json_mcap
from neuroevo.runs.runlog import (BEST_SCHEMA, STATS_SCHEMA, TOPIC_BEST, TOPIC_STATS, RunLogWriter,
                             read_config, read_generations, read_runlog,
                             runlog_path, salvage, term_stats)
from neuroevo.evolution.loop import genome_sha256

CONFIG = {"seed": 7, "population": {"size": 8}, "task": {"name": "hold", "angle_deg": 90.0},
          "fitness": {"weights": [1.0, 0.5]}}


def _gen_data(g, tag=0.0):
    rng = np.random.default_rng([g, int(tag * 1000)])
    err = rng.random(8)
    stats = {"terms": {"error": err, "effort": {"min": 0.0, "mean": 0.5, "max": 1.0 + g}},
             "diversity": 0.1 * g, "eval_time_s": 0.25, "evaluations": 8 * (g + 1)}
    best = {"fitness": float(err.min()) + tag, "metrics": {"rms_error": err.min(), "diverged": 0},
            "genes": rng.standard_normal(5)}
    return stats, best


def _write(path, gens, tag=0.0, close=True, **kw):
    w = RunLogWriter(path, CONFIG, **kw)
    ends = []
    for g in gens:
        w.write_generation(g, *_gen_data(g, tag))
        ends.append(os.path.getsize(w.path))
    if close:
        w.close()
    return w, ends


def test_roundtrip_contents(tmp_path):
    _write(tmp_path, range(4))
    log = read_runlog(tmp_path)
    assert log.finished and log.problem is None
    assert log.config == CONFIG
    assert [g["generation"] for g in log.generations] == [0, 1, 2, 3]
    for g in log.generations:
        stats, best = _gen_data(g["generation"])
        assert g["best"]["fitness"] == best["fitness"]  # exact float round trip
        assert np.array_equal(np.array(g["best"]["genes"]), best["genes"])
        assert g["best"]["genes_sha256"] == genome_sha256(best["genes"])
        assert g["stats"]["terms"]["error"] == term_stats({"e": stats["terms"]["error"]})["e"]
        assert g["stats"]["evaluations"] == stats["evaluations"]
    # JSON messages with the JSON schemas, as MCAP says
    c = read_json_mcap(runlog_path(tmp_path))
    assert c.schemas["neuroevo.GenerationStats"] == STATS_SCHEMA
    assert c.schemas["neuroevo.GenerationBest"] == BEST_SCHEMA
    assert c.topics == {TOPIC_STATS: STATS_SCHEMA["title"], TOPIC_BEST: BEST_SCHEMA["title"]}
    assert [m.log_time for m in c.by_topic(TOPIC_STATS)] == [g * 10**9 for g in range(4)]
    md = dict(c.metadata)
    assert json.loads(md["config"]["task.angle_deg"]) == 90.0
    assert [a[0] for a in c.attachments] == ["config.resolved.json"]


def test_standard_mcap_reader_reads_finished_log(tmp_path):
    from mcap.reader import make_reader
    _write(tmp_path, range(3))
    with open(runlog_path(tmp_path), "rb") as fh:
        r = make_reader(fh)
        topics = [ch.topic for _s, ch, _m in r.iter_messages()]
        assert r.get_summary().statistics.message_count == 6
    assert topics.count(TOPIC_BEST) == 3


def test_nonfinite_fitness_round_trips(tmp_path):
    w = RunLogWriter(tmp_path, CONFIG)
    stats, best = _gen_data(0)
    best["fitness"] = float("inf")
    stats["terms"]["error"] = np.array([1.0, np.inf])
    w.write_generation(0, stats, best)
    w.close()
    g = read_generations(tmp_path)[0]
    assert g["best"]["fitness"] == float("inf")
    assert g["stats"]["terms"]["error"]["max"] == float("inf")


def test_truncated_at_any_offset_keeps_finished_generations(tmp_path):
    w, ends = _write(tmp_path / "a.mcap", range(6), close=False)
    data = open(w.path, "rb").read()
    assert len(data) == ends[-1]  # unfinished: no footer, nothing after the last flush
    start = ends[0] - 1
    rnd = random.Random(1)
    offsets = sorted(set([rnd.randrange(start, len(data) + 1) for _ in range(150)]
                         + [e + d for e in ends for d in (-1, 0, 1)]))
    for cut in offsets:
        cut = min(cut, len(data))
        p = tmp_path / "cut.mcap"
        p.write_bytes(data[:cut])
        got = [g["generation"] for g in read_generations(p)]
        expect = [g for g, e in enumerate(ends) if e <= cut]
        # a generation whose chunk is whole but whose trailing message index was cut
        # is still complete (its chunk is CRC-checked): it may show up too
        assert got in (expect, expect + [len(expect)]), cut


def test_unfinished_log_is_readable_while_written(tmp_path):
    w, _ = _write(tmp_path, range(3), close=False)
    assert [g["generation"] for g in read_generations(tmp_path)] == [0, 1, 2]
    w.write_generation(3, *_gen_data(3))
    assert [g["generation"] for g in read_generations(tmp_path)] == [0, 1, 2, 3]
    assert not read_runlog(tmp_path).finished


def test_salvage_makes_a_valid_file(tmp_path):
    from mcap.reader import make_reader
    w, ends = _write(tmp_path, range(5), close=False)
    p = runlog_path(tmp_path)
    data = p.read_bytes()
    p.write_bytes(data[: ends[3] + 17])  # gen 4 half written
    assert salvage(tmp_path) == 4
    log = read_runlog(tmp_path)
    assert log.finished and log.problem is None
    assert [g["generation"] for g in log.generations] == [0, 1, 2, 3]
    assert log.config == CONFIG
    with open(p, "rb") as fh:  # the summary is there: a seeking reader indexes it
        assert make_reader(fh).get_summary().statistics.message_count == 8


_CHILD = textwrap.dedent("""
    import sys
    sys.path.insert(0, {testdir!r})
    from test_runlog import CONFIG, _gen_data
    from neuroevo.runs.runlog import RunLogWriter
    w = RunLogWriter({path!r}, CONFIG)
    g = 0
    while True:
        w.write_generation(g, *_gen_data(g))
        print(g, flush=True)
        sys.stdin.readline()  # the parent's go-ahead for the next generation
        g += 1
""")


@pytest.mark.parametrize("delay_ms", [0.0, 1.0, 3.0])
def test_sigkill_mid_run_keeps_every_finished_generation(tmp_path, delay_ms):
    import time
    path = str(tmp_path / "runlog.mcap")
    code = _CHILD.format(testdir=os.path.dirname(__file__), path=path)
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    try:
        last = -1
        while last < 12:
            line = proc.stdout.readline()
            assert line, "child died"
            last = int(line)
            proc.stdin.write("go\n")
            proc.stdin.flush()
        time.sleep(delay_ms / 1000.0)  # the child is writing generation last + 1 (or done)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    got = [g["generation"] for g in read_generations(path)]
    # every generation finished before the kill is there, none twice; only the one being
    # written when the signal came (last + 1) may or may not be
    assert got in (list(range(last + 1)), list(range(last + 2)))
    assert not read_runlog(path).finished
    assert salvage(path) == len(got)
    assert read_runlog(path).finished


def test_resume_drops_generations_after_checkpoint_and_continues(tmp_path):
    _write(tmp_path, range(8), close=False)  # killed after logging gen 7
    # resumed from the checkpoint of generation 4: gens 5.. are recomputed (tag 1)
    w, _ = _write(tmp_path, range(5, 10), tag=1.0, resume=True, keep_up_to=4)
    gens = read_generations(tmp_path)
    assert [g["generation"] for g in gens] == list(range(10))
    for g in gens:
        tag = 0.0 if g["generation"] <= 4 else 1.0
        assert g["best"]["fitness"] == _gen_data(g["generation"], tag)[1]["fitness"]
    c = read_json_mcap(runlog_path(tmp_path))
    assert len(c.by_topic(TOPIC_STATS)) == 10 and len(c.by_topic(TOPIC_BEST)) == 10
    assert c.finished


def test_resume_after_truncation_and_twice(tmp_path):
    w, ends = _write(tmp_path, range(6), close=False)
    p = runlog_path(tmp_path)
    p.write_bytes(p.read_bytes()[: ends[4] + 5])  # gen 5 lost by the crash
    w2 = RunLogWriter(tmp_path, CONFIG, resume=True)  # keep all complete ones
    assert w2.last_generation == 4
    with pytest.raises(ValueError, match="not after"):
        w2.write_generation(4, *_gen_data(4))
    for g in (5, 6):
        w2.write_generation(g, *_gen_data(g))
    w3 = RunLogWriter(tmp_path, CONFIG, resume=True, keep_up_to=6)  # w2 killed
    w3.write_generation(7, *_gen_data(7))
    w3.close()
    assert [g["generation"] for g in read_generations(tmp_path)] == list(range(8))


def test_resume_without_log_starts_one_and_bad_file_is_user_error(tmp_path):
    w = RunLogWriter(tmp_path, CONFIG, resume=True, keep_up_to=3)
    assert w.last_generation is None
    w.close()
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(UserError, match="bad.mcap"):
        RunLogWriter(bad, CONFIG, resume=True)


def test_bad_messages_are_refused(tmp_path):
    w = RunLogWriter(tmp_path, CONFIG)
    stats, best = _gen_data(0)
    del stats["diversity"]
    with pytest.raises(ValueError, match="diversity"):
        w.write_generation(0, stats, best)
    stats, best = _gen_data(0)
    best["genes"] = [1.0, float("nan")]
    with pytest.raises(ValueError, match="best of generation 0"):
        w.write_generation(0, stats, best)
    w.close()
    assert read_generations(tmp_path) == []
    assert read_config(tmp_path) == CONFIG


def test_to_jsonable_array_fast_path_matches_the_element_walk():
    """Arrays take a ``tolist`` fast path; the result must equal walking each element:
    Python floats / ints / bools, and the non-finite strings where they occur."""
    from neuroevo.runs.mcap_json import dumps, to_jsonable

    def walk(a):  # the element-by-element definition, written independently
        if isinstance(a, list):
            return [walk(v) for v in a]
        if isinstance(a, bool):
            return a
        if isinstance(a, int):
            return a
        if math.isnan(a):
            return "NaN"
        if math.isinf(a):
            return "Infinity" if a > 0 else "-Infinity"
        return float(a)

    cases = [np.array([0.1, -2.5, 1e300]), np.array([[1.0, np.nan], [np.inf, -np.inf]]),
             np.arange(5, dtype=np.int32), np.array([True, False]), np.float64(3.25) * np.ones(()),
             np.array([], dtype=np.float64)]
    for a in cases:
        got = to_jsonable(a)
        assert got == walk(a.tolist())
        assert json.dumps(got) == json.dumps(walk(a.tolist()))  # 1 and 1.0 print differently
        assert dumps({"a": a}) == dumps(to_jsonable({"a": a}), jsonable=True)


def test_loads_skips_the_nonfinite_walk_only_where_it_cannot_matter():
    """``mcap_json.loads`` equals ``restore_nonfinite(json.loads(...))`` on texts with
    and without non-finite strings, and on one that spells "NaN" with a \\u escape (as
    another JSON writer may), where a bytes check on the plain names alone would miss it."""
    from neuroevo.runs.mcap_json import dumps, loads, restore_nonfinite
    texts = [dumps({"a": [1.0, math.nan], "b": {"c": -math.inf, "d": "x"}}),
             dumps({"a": [1.0, 2.5], "b": {"c": 3, "d": "Infinity is far"}}),
             b'{"a":"\\u004eaN","b":["-\\u0049nfinity"]}',
             b'{"Infinity":1,"k":"NaN"}']
    for t in texts:
        want = restore_nonfinite(json.loads(t))
        got = loads(t)
        assert json.dumps(got, sort_keys=True) == json.dumps(want, sort_keys=True)
    got = loads(texts[2])
    assert math.isnan(got["a"]) and got["b"] == [-math.inf]
