"""Motoneuron noise and the common_drive encoding through evaluate and whole runs: the same
bits on 1 and 2 threads, in both kernels, for any batch split, resumed, on Dask, replayed;
every individual of a generation meets the same noise (common random numbers)."""

import json

import numpy as np
import pytest

import genomes
import neuroevo
from neuroevo.cli import main
from neuroevo.sim.evaluate import Metrics
from neuroevo.sim.tasks import HoldTask
from plant import PlantParams

NOISE = {"mn_noise_sigma_mV": 2.0, "common_noise_sigma_mV": 1.5, "common_noise_band_hz": [1.0, 3.0]}
TASK = HoldTask(episodes=2, duration_s=0.6, settle_s=0.2)


def _eval(enc, g, **kw):
    return neuroevo.evaluate(g, enc, TASK, PlantParams(), seed=3, generation=kw.pop("generation", 1), **kw)


@pytest.mark.parametrize("name,params", [("direct", NOISE), ("common_drive", {"order": "sized", **NOISE}),
                                         ("common_drive", {"mn_noise_sigma_mV": 3.0})])
def test_noise_gives_the_same_bits_everywhere(name, params):
    enc = genomes.make_encoding(name, **params)
    g = enc.random_genomes(np.random.default_rng(0), 7)
    if name == "common_drive":
        g[:, enc.slices["gain"]] = 1.0       # the motoneurons take part
    g[6] = g[1]                                # a twin of individual 1
    ref = _eval(enc, g, threads=1, kernel="lockstep")
    assert ref.spikes_per_mu.sum() > 0 and not ref.diverged.all()
    assert ref.equal(_eval(enc, g, threads=2, kernel="lockstep"))
    assert ref.equal(_eval(enc, g, threads=2, kernel="pair"))
    assert ref.equal(_eval(enc, g, threads=1, kernel="pair"))
    parts = [_eval(enc, g[a:b], index_offset=a, threads=2) for a, b in ((0, 2), (2, 5), (5, 7))]
    joined = {f: np.concatenate([getattr(p, f) for p in parts]) for f in ref.as_dict()}
    assert ref.equal(Metrics.from_dict(joined))
    # the traced re-run (evaluate checks its bits against the batch run)
    tr = _eval(enc, g, trace_individuals=[6], threads=2).trace[6]
    assert tr["mn_spikes"].sum() == ref.spikes_per_mu[6].sum()
    # common random numbers: the twin scores exactly as individual 1
    for f, a in ref.as_dict().items():
        assert np.array_equal(a[6], a[1]), f
    # the noise acts, and a new generation draws new noise
    quiet = genomes.make_encoding(name, **{k: v for k, v in params.items() if "noise" not in k})
    assert not ref.equal(_eval(quiet, g))
    assert not ref.equal(_eval(enc, g, generation=2))


def test_noise_off_is_todays_evaluation():
    """sigma 0 with a non-default band: the noise-free bits (no arithmetic on the zero path)."""
    base = genomes.make_encoding("direct")
    zero = genomes.make_encoding("direct", mn_noise_sigma_mV=0.0, common_noise_band_hz=[2.0, 5.0])
    g = base.random_genomes(np.random.default_rng(4), 4)
    assert _eval(base, g).equal(_eval(zero, g))


TINY = """\
name: tiny-noise
seed: 2
population: 6
generations: 3
encoding:
  name: common_drive
  params: {{n_cmd: 2, n_inter: 2, order: sized, mn_noise_sigma_mV: 2.0, common_noise_sigma_mV: 1.0}}
task: {{name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}}
algorithm: {{name: {alg}}}
"""


def _inspect(capsys, run_dir):
    capsys.readouterr()
    assert main(["inspect", str(run_dir), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("alg", ["ga", "cmaes"])
def test_run_resume_and_replay_with_noise(capsys, tmp_path, alg):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY.format(alg=alg))
    assert main(["run", str(exp), "--out", str(tmp_path / "a"), "--no-progress"]) == 0
    assert main(["run", str(exp), "--out", str(tmp_path / "b"), "--generations", "1", "--no-progress"]) == 0
    assert main(["resume", str(tmp_path / "b"), "--generations", "3", "--no-progress"]) == 0
    a, b = _inspect(capsys, tmp_path / "a"), _inspect(capsys, tmp_path / "b")
    assert a["best_genome_sha256"] == b["best_genome_sha256"] and a["best_fitness"] == b["best_fitness"]
    # beta per champion, as the genome says
    order = a["recruitment_order"]
    rec = genomes.load_genome(tmp_path / "a" / "best_genome.json")
    enc = rec.encoding
    assert enc.name == "common_drive" and enc.params.mn_noise_sigma_mV == 2.0
    assert order["order"] == "sized"
    assert order["beta"]["muscle1"] == float(np.clip(rec.genes, enc.lower, enc.upper)[enc.slices["beta"]][0])
    capsys.readouterr()
    assert main(["replay", str(tmp_path / "a")]) == 0
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    assert (tmp_path / "a" / "replay.mcap").is_file()


def test_resume_on_dask_with_noise_gives_the_same_bits(capsys, tmp_path):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY.format(alg="ga"))
    assert main(["run", str(exp), "--out", str(tmp_path / "a"), "--no-progress"]) == 0
    assert main(["run", str(exp), "--out", str(tmp_path / "b"), "--generations", "1", "--no-progress"]) == 0
    code = main(["resume", str(tmp_path / "b"), "--generations", "3", "--backend", "dask",
                 "--workers", "2", "--no-progress"])
    assert code == 0, capsys.readouterr().err
    a, b = _inspect(capsys, tmp_path / "a"), _inspect(capsys, tmp_path / "b")
    assert a["best_genome_sha256"] == b["best_genome_sha256"] and a["best_fitness"] == b["best_fitness"]
