"""The streamed replay (``replay_run(..., chunk_s=...)``, what ``neuroevo replay`` does
without ``--plots``) writes the same bytes as the one-shot replay that holds the whole
trace: a chunk that does not divide the episode, several episodes, the studies' kind of
controller (common drive, motoneuron noise, a graded pool)."""

import pytest

from neuroevo.errors import UserError
from neuroevo.cli import main
from neuroevo.config import validate_dict
from neuroevo.runs.replay import replay_run
from neuroevo.runs.replay_log import ReplayLogWriter, write_replay_mcap
from neuroevo.runs.mcap_json import read_json_mcap
from neuroevo.runs.run import start_run
from neuroevo.sim.episode_trace import synthetic_trace
from neuroevo.view import foxglove as fx
from plant import PlantParams

CASES = {
    "direct": {"encoding": {"name": "direct", "params": {"n_inter": 4}},
               "task": {"name": "hold", "episodes": 2, "duration_s": 0.3, "settle_s": 0.1}},
    "common_drive_graded_noise": {
        "plant": {"pool": "graded", "pool_units": 4},
        "encoding": {"name": "common_drive",
                     "params": {"order": "sized", "n_inter": 4, "mn_noise_sigma_mV": 2.0,
                                "common_noise_sigma_mV": 1.0, "common_noise_band_hz": [1.0, 3.0]}},
        "task": {"name": "hold", "episodes": 2, "duration_s": 0.3, "settle_s": 0.1,
                 "encoder_noise_sigma": 0.2}},
}


@pytest.fixture(scope="module", params=sorted(CASES))
def run_dir(request, tmp_path_factory):
    cfg = validate_dict({"name": "tiny", "seed": 5, "population": 4, "generations": 2,
                         **CASES[request.param]})
    d = tmp_path_factory.mktemp(request.param) / "run"
    start_run(cfg, d, progress=False)
    return d


def test_streamed_replay_is_the_one_shot_bytes(run_dir, tmp_path):
    whole = replay_run(run_dir, generation=1, out=tmp_path / "whole.mcap")
    assert whole.matches and len(whole.episodes) == 2
    for chunk_s in (0.07, 0.01, 5.0):          # 7 steps of 10 ms: 30 = 4 x 7 + 2
        part = replay_run(run_dir, generation=1, out=tmp_path / f"part{chunk_s}.mcap", chunk_s=chunk_s)
        assert part.matches and part.fitness == whole.fitness
        assert part.counts == whole.counts and part.episodes == []
        assert (tmp_path / f"part{chunk_s}.mcap").read_bytes() == (tmp_path / "whole.mcap").read_bytes()
    # the command line streams, to the same bytes
    assert main(["replay", str(run_dir), "--generation", "1", "--out", str(tmp_path / "cli.mcap")]) == 0
    assert (tmp_path / "cli.mcap").read_bytes() == (tmp_path / "whole.mcap").read_bytes()
    n = len(read_json_mcap(tmp_path / "cli.mcap").by_topic("/joint"))
    assert n == 2 * 30


def test_bad_chunk_is_refused(run_dir, tmp_path):
    for bad in (0, -1.0, float("nan"), "1"):
        with pytest.raises(UserError, match="chunk_s"):
            replay_run(run_dir, out=tmp_path / "x.mcap", chunk_s=bad)


def test_log_writer_by_ranges_is_write_replay_mcap(tmp_path):
    """Traces handed over in ranges (3 + 1 + rest steps) give write_replay_mcap's bytes."""
    trs = [synthetic_trace(40, seed=1), synthetic_trace(25, seed=2)]
    trs[1]["theta"][5] = float("nan")                     # a diverged step: JSON null
    from neuroevo.sim.episode_trace import episode_trace
    norm = [episode_trace(t) for t in trs]
    geom = fx.LimbGeometry.from_params(PlantParams())
    meta = {"run_dir": "x", "generation": 0}
    want = write_replay_mcap(tmp_path / "a.mcap", norm, geom, meta)

    def cut(tr, a, b):
        n = len(tr["theta"])
        return {k: (v[a:b] if hasattr(v, "shape") and getattr(v, "ndim", 0) >= 1 and v.shape[0] == n
                    and k not in ("unit_muscle", "unit_index", "unit_c0_nominal_gf") else v)
                for k, v in tr.items()}

    with ReplayLogWriter(tmp_path / "b.mcap", geom, meta) as w:
        for tr in norm:
            n = len(tr["theta"])
            for a, b in ((0, 3), (3, 4), (4, n)):
                w.write_steps(cut(tr, a, b), a)
            w.end_episode()
    assert w.counts == want
    assert (tmp_path / "b.mcap").read_bytes() == (tmp_path / "a.mcap").read_bytes()
    with pytest.raises(ValueError, match="k0"):
        with ReplayLogWriter(tmp_path / "c.mcap", geom) as w:
            w.write_steps(cut(norm[0], 3, 5), 3)
    assert not (tmp_path / "c.mcap").exists() and not (tmp_path / "c.mcap.tmp").exists()
