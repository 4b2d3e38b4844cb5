"""A corpus of bad inputs: each gives exit status 2 and one clear line on stderr, no traceback.

YAML cases live in tests/bad_inputs/*.yaml, each starting with
``# expect: <text the message must contain>`` (file name and line included).
The run-folder cases (foreign or truncated checkpoint, genome file of the
wrong encoding, ...) are built here.
"""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from neuroevo.runs import checkpoint as ck
from neuroevo.cli import main

HERE = pathlib.Path(__file__).resolve().parent
CORPUS = sorted((HERE / "bad_inputs").glob("*.yaml"))

def _fails(capsys, argv, expect):
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines, "no message on stderr"
    assert "Traceback" not in err
    assert expect in lines[-1], lines[-1]
    assert all(ln.startswith("warning:") for ln in lines[:-1]), err
    return lines[-1]


def _expect(path):
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: ")
    return first[len("# expect: "):]


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_corpus_validate(capsys, path):
    _fails(capsys, ["validate", path], _expect(path))


@pytest.mark.parametrize("path", CORPUS[:3], ids=[p.stem for p in CORPUS[:3]])
def test_corpus_run(capsys, tmp_path, path):
    _fails(capsys, ["run", path, "--out", tmp_path / "r"], _expect(path))
    assert not (tmp_path / "r").exists()


def test_missing_file(capsys, tmp_path):
    _fails(capsys, ["run", tmp_path / "nope.yaml"], "nope.yaml: no such file")


def test_bad_set_flag(capsys):
    _fails(capsys, ["validate", CORPUS[0], "--set", "population"], "expected KEY=VALUE")
    _fails(capsys, ["validate", HERE / "bad_inputs" / "wrong_type.yaml", "--set",
                    "generations=3", "--set", "population=zero"],
           "population: expected an integer, got 'zero'")


def test_bad_cli_usage_is_one_line(capsys):
    with pytest.raises(SystemExit) as ei:
        main(["run", "--generations", "many", "x.yaml"])
    assert ei.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "invalid int value" in err[0]


@pytest.fixture()
def run_dir(tmp_path, tiny_experiment):
    exp = tiny_experiment()
    assert main(["run", str(exp), "--out", str(tmp_path / "run"), "--no-progress"]) == 0
    return tmp_path / "run"


def test_not_a_run_folder(capsys, tmp_path):
    _fails(capsys, ["resume", tmp_path / "nothing"], "no such run folder")
    (tmp_path / "empty").mkdir()
    _fails(capsys, ["resume", tmp_path / "empty"], "not a run folder")
    _fails(capsys, ["inspect", tmp_path / "empty"], "no checkpoints found")


def test_truncated_only_checkpoint(capsys, run_dir):
    for _, p in ck.list_checkpoints(run_dir)[:-1]:
        p.unlink()
    newest = ck.list_checkpoints(run_dir)[-1][1]
    newest.write_bytes(newest.read_bytes()[:100])
    msg = _fails(capsys, ["resume", run_dir, "--generations", "4"], "no valid checkpoint")
    assert "unreadable JSON" in msg


def test_foreign_checkpoint_file(capsys, run_dir):
    for _, p in ck.list_checkpoints(run_dir):
        p.write_text(json.dumps({"format": "someone-elses", "version": 3}))
    _fails(capsys, ["resume", run_dir, "--generations", "4"], "not a neuroevo checkpoint")


def test_checkpoint_of_another_run(capsys, tmp_path, run_dir, tiny_experiment):
    other = tiny_experiment("other.yaml", seed=3)
    assert main(["run", str(other), "--out", str(tmp_path / "other"), "--no-progress"]) == 0
    # move the other run's checkpoints into this run folder
    for _, p in ck.list_checkpoints(run_dir):
        p.unlink()
    for _, p in ck.list_checkpoints(tmp_path / "other"):
        for f in (p, p.with_suffix(".npz")):
            (run_dir / "checkpoints" / f.name).write_bytes(f.read_bytes())
    _fails(capsys, ["resume", run_dir, "--generations", "4"],
           "resume refused: config changed since the checkpoint: seed: 3 -> 2")


def test_genome_file_of_wrong_encoding(capsys, tmp_path, tiny_experiment):
    import genomes
    from genomes import io as gio
    enc = genomes.make_encoding("direct", n_cmd=2, n_inter=3)
    g = tmp_path / "g.json"
    gio.save_genome(g, enc, enc.random_genomes(np.random.default_rng(0), 1)[0])
    exp = tiny_experiment("seeded.yaml", initial_genomes=str(g))
    _fails(capsys, ["run", exp, "--out", tmp_path / "r"], "initial_genomes:")
    assert not (tmp_path / "r").exists()
    capsys.readouterr()
    code = main(["run", str(exp), "--out", str(tmp_path / "r2")])
    err = capsys.readouterr().err
    assert code == 2 and "n_inter" in err and "but the experiment uses" in err


def test_malformed_genome_file(capsys, tmp_path, tiny_experiment):
    g = tmp_path / "g.json"
    g.write_text('{"format": "neuroevo-genome", "version": 1, "kind": "single"')
    exp = tiny_experiment("seeded.yaml", initial_genomes=str(g))
    _fails(capsys, ["run", exp, "--out", tmp_path / "r"], "not valid JSON")


def test_generations_below_checkpoint(capsys, run_dir):
    _fails(capsys, ["resume", run_dir, "--generations", "1"], "already holds 2 generations")


def test_console_script_exit_status(tmp_path):
    """The installed entry point: exit 2, one line, no traceback."""
    r = subprocess.run([sys.executable, "-m", "neuroevo.cli", "validate",
                        str(HERE / "bad_inputs" / "unknown_operator.yaml")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "unknown operator 'gausian'" in r.stderr
