"""Every experiment in experiments/ validates, is documented, and runs (shrunk) end to end."""
import json
import pathlib

import pytest

from neuroevo.cli import main
from neuroevo.config import load_experiment

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXPERIMENTS = sorted((ROOT / "experiments").glob("*.yaml"))

SHRINK = ["--set", "population=8", "--set", "task.episodes=1", "--set", "task.duration_s=1.0",
          "--set", "task.settle_s=0.2", "--no-progress"]


def test_one_experiment_per_task_and_a_demo(task_name):
    """experiments/<task>.yaml for every registered task (neuroevo.sim.tasks.TASKS)."""
    names = {p.stem for p in EXPERIMENTS}
    assert "demo" in names and task_name in names
    assert load_experiment(ROOT / "experiments" / f"{task_name}.yaml").task.name == task_name


@pytest.mark.parametrize("path", EXPERIMENTS, ids=[p.stem for p in EXPERIMENTS])
def test_validates_and_is_documented(capsys, path):
    assert main(["validate", str(path)]) == 0
    text = path.read_text()
    first = text.splitlines()[0]
    assert first == "# yaml-language-server: $schema=./schema.json"
    header = "\n".join(ln for ln in text.splitlines() if ln.startswith("#"))
    for word in ("Asks:", "Takes:", "Expect:"):
        assert word in header, f"{path.name}: header lacks {word}"
    assert "MEASURED" not in header, f"{path.name}: header still has a placeholder"


@pytest.mark.parametrize("path", EXPERIMENTS, ids=[p.stem for p in EXPERIMENTS])
def test_runs_two_generations_shrunk(capsys, tmp_path, path):
    out = tmp_path / "run"
    code = main(["run", str(path), "--out", str(out), "--generations", "2"] + SHRINK)
    assert code == 0, capsys.readouterr().err
    capsys.readouterr()
    assert main(["inspect", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["generation"] == 1
    cfg = load_experiment(path)
    lam = getattr(cfg.algorithm, "lambda_", None) if cfg.algorithm.name == "mu_plus_lambda" else None
    assert info["evaluations"] == 8 + (lam or 8)
    assert info["best_fitness"] == info["best_fitness"]       # not NaN


def test_schema_file_is_current():
    from neuroevo.config import experiment_json_schema
    committed = json.loads((ROOT / "experiments" / "schema.json").read_text())
    assert committed == json.loads(json.dumps(experiment_json_schema())), \
        "regenerate it: neuroevo schema --out experiments/schema.json"


def test_schema_checks_files_as_an_editor_would():
    """The committed JSON Schema (what the YAML language server reads) accepts every
    experiment and rejects an unknown operator and an unknown key."""
    import jsonschema
    import yaml
    schema = json.loads((ROOT / "experiments" / "schema.json").read_text())
    jsonschema.Draft7Validator.check_schema(schema)
    v = jsonschema.Draft7Validator(schema)
    for path in EXPERIMENTS:
        errors = [e.message for e in v.iter_errors(yaml.safe_load(path.read_text()))]
        assert not errors, (path.name, errors[:2])
    for bad in ("unknown_operator.yaml", "unknown_key.yaml", "negative_population.yaml"):
        data = yaml.safe_load((ROOT / "tests" / "config" / "bad_inputs" / bad).read_text())
        assert list(v.iter_errors(data)), bad
