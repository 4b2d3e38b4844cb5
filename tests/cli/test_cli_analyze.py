"""neuroevo analyze / baseline / replay --genome: wired, one JSON object with --json,
bad input one line and exit status 2."""

import json
import shutil

import pytest

from neuroevo.cli import main

TINY = """
name: tiny-cli-analyze
seed: 4
population: 6
generations: 2
task: {name: hold, episodes: 2, duration_s: 1.0, settle_s: 0.2}
encoding: {name: direct, params: {n_inter: 4}}
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cli-analyze")
    exp = tmp / "tiny.yaml"
    exp.write_text(TINY)
    assert main(["run", str(exp), "--out", str(tmp / "run"), "--no-progress"]) == 0
    return tmp, exp, tmp / "run"


def _err_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_analyze_text_and_json(capsys, run):
    tmp, exp, rd = run
    capsys.readouterr()
    assert main(["analyze", str(rd), "--probe", "none"]) == 0
    out = capsys.readouterr().out
    assert "muscle1: rho" in out and "equal bit for bit" in out
    assert main(["analyze", str(rd), "--json", "--permutations", "1", "--generation", "0"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    d = json.loads(out)
    assert d["genome"]["source"] == "generation" and d["probe"]["name"] == "ramp"
    assert len(d["permutations"]["random"]) == 1
    assert main(["analyze", str(rd), "--probe", "none", "--plots", str(tmp / "pl")]) == 0
    assert (tmp / "pl" / "task" / "recruitment.png").stat().st_size > 0


def test_baseline_then_analyze_and_replay_it(capsys, run):
    tmp, exp, rd = run
    gfile = tmp / "sp.json"
    assert main(["baseline", "size-principle", str(exp), "--out", str(gfile)]) == 0
    assert gfile.is_file()
    capsys.readouterr()
    assert main(["analyze", str(rd), "--genome", str(gfile), "--probe", "none", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["genome"]["source"] == "file"
    assert main(["replay", str(rd), "--genome", str(gfile), "--out", str(tmp / "sp.mcap")]) == 0
    assert "no logged fitness" in capsys.readouterr().out
    assert (tmp / "sp.mcap").stat().st_size > 0


def test_bad_input_is_one_line_exit_2(capsys, run, tmp_path):
    tmp, exp, rd = run
    capsys.readouterr()
    assert main(["analyze", str(rd), "--probe", "nope"]) == 2
    assert "unknown probe 'nope'" in _err_line(capsys)
    assert main(["analyze", str(rd), "--permutations", "-1"]) == 2
    assert "--permutations" in _err_line(capsys)
    assert main(["baseline", "nope", str(exp), "--out", str(tmp_path / "x.json")]) == 2
    assert "unknown baseline" in _err_line(capsys)
    # a genome of another encoding (other n_inter: another length)
    other = tmp_path / "other.json"
    assert main(["baseline", "size-principle", str(exp), "--out", str(other),
                 "--set", "encoding.params.n_inter=3"]) == 0
    capsys.readouterr()
    for cmd in (["analyze", str(rd), "--genome", str(other)],
                ["replay", str(rd), "--genome", str(other), "--out", str(tmp_path / "o.mcap")]):
        assert main(cmd) == 2
        assert "n_inter 3" in _err_line(capsys)
    # a run folder without a checkpoint
    bare = tmp_path / "bare"
    shutil.copytree(rd, bare)
    shutil.rmtree(bare / "checkpoints")
    assert main(["analyze", str(bare)]) == 2
    assert "no checkpoints" in _err_line(capsys)
