"""The `neuroevo` command line on the real kernel (tiny runs)."""
import hashlib
import json
import pathlib
import subprocess
import sys

import pytest

from neuroevo.cli import main
from neuroevo.config import experiment_json_schema

ROOT = pathlib.Path(__file__).resolve().parents[2]

TINY = """\
name: tiny
seed: 4
population: 6
generations: 3
encoding: {name: direct, params: {n_cmd: 2, n_inter: 2}}
task: {name: hold, episodes: 1, duration_s: 0.5, settle_s: 0.2}
"""

SUBCOMMANDS = ["run", "resume", "replay", "validate", "inspect", "schema", "bench", "demo"]


@pytest.mark.parametrize("sub", [None] + SUBCOMMANDS)
def test_help_everywhere(capsys, sub):
    with pytest.raises(SystemExit) as ei:
        main(([sub] if sub else []) + ["--help"])
    assert ei.value.code == 0
    assert "usage:" in capsys.readouterr().out


def test_schema_prints_the_json_schema(capsys):
    assert main(["schema"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out == json.loads(json.dumps(experiment_json_schema()))
    assert "algorithm" in out["properties"]


def _inspect(capsys, run_dir):
    assert main(["inspect", str(run_dir), "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_run_inspect_resume_replay(capsys, tmp_path):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    out = tmp_path / "run"
    assert main(["run", str(exp), "--out", str(out), "--generations", "2", "--no-progress"]) == 0
    assert "generation 1" in capsys.readouterr().out
    info = _inspect(capsys, out)
    assert info["generation"] == 1 and info["evaluations"] == 12
    for k in ("best_fitness", "best_genome_sha256"):
        assert k in info
    # best_genome.json holds the genome inspect names
    from genomes import io as gio
    rec = gio.load_genome(out / "best_genome.json")
    assert hashlib.sha256(rec.genes.astype("<f8").tobytes()).hexdigest() == info["best_genome_sha256"]
    # resolved config saved beside the run, with relative paths only
    resolved = json.loads((out / "config.resolved.json").read_text())
    assert resolved["population"] == 6 and resolved["output"] is None
    assert (out / "config.resolved.yaml").is_file()
    assert main(["resume", str(out), "--generations", "3", "--no-progress"]) == 0
    capsys.readouterr()
    info2 = _inspect(capsys, out)
    assert info2["generation"] == 2 and info2["evaluations"] == 18
    assert info2["best_fitness"] <= info["best_fitness"]
    # the same experiment straight to 3 generations gives the same bits
    assert main(["run", str(exp), "--out", str(tmp_path / "straight"), "--no-progress"]) == 0
    capsys.readouterr()
    info3 = _inspect(capsys, tmp_path / "straight")
    assert info3["best_genome_sha256"] == info2["best_genome_sha256"]
    assert info3["best_fitness"] == info2["best_fitness"]
    # replay: the subcommand is wired to neuroevo.runs.replay.replay_run
    code = main(["replay", str(out), "--out", str(tmp_path / "r.mcap")])
    assert code == 0, capsys.readouterr().err
    assert (tmp_path / "r.mcap").stat().st_size > 0


def test_run_flags_override(capsys, tmp_path):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    out = tmp_path / "run"
    assert main(["run", str(exp), "--out", str(out), "--generations", "1", "--seed", "9",
                 "--backend", "local", "--threads", "1", "--set", "population=4",
                 "--no-progress"]) == 0
    capsys.readouterr()
    resolved = json.loads((out / "config.resolved.json").read_text())
    assert resolved["seed"] == 9 and resolved["population"] == 4
    assert resolved["backend"] == {"name": "local", "threads": 1}
    assert _inspect(capsys, out)["evaluations"] == 4


def test_validate_prints_resolved(capsys, tmp_path):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    assert main(["validate", str(exp)]) == 0
    assert capsys.readouterr().out.startswith("ok: ")
    assert main(["validate", str(exp), "--print"]) == 0
    import yaml
    d = yaml.safe_load(capsys.readouterr().out)
    assert d["algorithm"]["mutation"]["name"] == "gaussian"      # defaults filled in


def test_internal_error_is_not_swallowed(monkeypatch, tmp_path):
    """Anything but a UserError propagates (traceback, exit status 1 from the console script)."""
    import neuroevo.runs.run as run
    def boom(*a, **k):
        raise RuntimeError("internal")
    monkeypatch.setattr(run, "start_run", boom)
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    with pytest.raises(RuntimeError):
        main(["run", str(exp), "--out", str(tmp_path / "r")])


def test_console_script_progress_quiet_when_not_a_terminal(tmp_path):
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    r = subprocess.run([sys.executable, "-m", "neuroevo.cli", "run", str(exp), "--out",
                        str(tmp_path / "run"), "--generations", "1"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""          # no progress bar: stderr is a pipe


def test_resume_on_dask_gives_the_same_bits(capsys, tmp_path):
    """Local k generations, resumed on a 2-worker dask LocalCluster: same as local straight."""
    exp = tmp_path / "tiny.yaml"
    exp.write_text(TINY)
    assert main(["run", str(exp), "--out", str(tmp_path / "a"), "--no-progress"]) == 0
    assert main(["run", str(exp), "--out", str(tmp_path / "b"), "--generations", "1",
                 "--no-progress"]) == 0
    code = main(["resume", str(tmp_path / "b"), "--generations", "3", "--backend", "dask",
                 "--workers", "2", "--no-progress"])
    assert code == 0, capsys.readouterr().err
    capsys.readouterr()
    a, b = _inspect(capsys, tmp_path / "a"), _inspect(capsys, tmp_path / "b")
    assert a["best_genome_sha256"] == b["best_genome_sha256"]
    assert a["best_fitness"] == b["best_fitness"]
    import yaml
    assert yaml.safe_load((tmp_path / "b" / "config.resolved.yaml").read_text())["backend"][
        "name"] == "dask"


def test_demo_subcommand(capsys, tmp_path):
    """`neuroevo demo` (what `make demo` runs): demo.yaml, run then replay; a rerun continues."""
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--generations", "1", "--no-progress"]) == 0
    o = capsys.readouterr()
    assert "equal bit for bit" in o.out
    assert (out / "replay.mcap").is_file() and any((out / "plots").glob("*.png"))
    assert main(["demo", "--out", str(out), "--generations", "1", "--no-progress"]) == 0
    assert "continued the run" in capsys.readouterr().err
    assert not (tmp_path / "demo-2").exists()


def test_inspect_nsga2_reports_the_front(capsys, tmp_path):
    exp = tmp_path / "mo.yaml"
    exp.write_text(TINY.replace("population: 6", "population: 8")
                   + "algorithm: {name: nsga2}\n"
                   + "fitness: {mode: multiobjective, objectives: [error, effort]}\n")
    assert main(["run", str(exp), "--out", str(tmp_path / "r"), "--no-progress"]) == 0
    capsys.readouterr()
    info = _inspect(capsys, tmp_path / "r")
    assert info["objectives"] == ["error", "effort"]
    front = info["pareto_front"]
    assert 1 <= len(front) <= 8 and all(len(p) == 2 for p in front)
    # no point of the front dominates another
    for a in front:
        for b in front:
            assert not (all(x <= y for x, y in zip(a, b)) and any(x < y for x, y in zip(a, b)))


def test_scheduler_or_workers_imply_dask_and_conflict_with_local(capsys):
    import argparse

    from neuroevo.cli import _overrides
    ns = argparse.Namespace(backend=None, scheduler=None, workers=3, threads=None)
    assert _overrides(ns)["backend"] == {"name": "dask", "workers": 3}
    ns = argparse.Namespace(backend=None, scheduler="tcp://127.0.0.1:8786", workers=None, threads=None)
    assert _overrides(ns)["backend"] == {"name": "dask", "scheduler": "tcp://127.0.0.1:8786"}
    assert main(["run", "experiments/demo.yaml", "--backend", "local", "--workers", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--backend dask" in err[0]
