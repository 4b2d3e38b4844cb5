"""The experiment schema: defaults, strictness, error lines, hashing, JSON Schema."""
import pathlib

import pytest

from neuroevo.config import (ExperimentConfig, config_hash,
                             load_experiment, parse_experiment, resolved_dict, apply_overrides)
from neuroevo.errors import UserError

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _err(text: str) -> str:
    with pytest.raises(UserError) as ei:
        parse_experiment(text, "x.yaml")
    msg = str(ei.value)
    assert "\n" not in msg
    return msg


def test_defaults_fill_in():
    cfg = parse_experiment("name: t\n", "x.yaml")
    assert cfg.population == 40 and cfg.algorithm.name == "ga"
    assert cfg.algorithm.mutation.name == "gaussian"
    assert cfg.checkpoint.interval == 1
    assert cfg.task.name == "hold"
    assert cfg.run_dir == "runs/t"
    d = resolved_dict(cfg)
    # the resolved dict validates back to the same config
    assert ExperimentConfig.model_validate(d) == cfg


def test_unknown_operator_names_line_and_choices():
    text = "name: t\nalgorithm:\n  name: ga\n  mutation:\n    name: gausian\n"
    msg = _err(text)
    assert msg == ("x.yaml:5: algorithm.mutation.name: unknown operator 'gausian' "
                   "(expected one of: gaussian, polynomial_bounded)")


def test_unknown_key_line():
    msg = _err("name: t\nfitness:\n  mode: weighted\n  wieghts: {}\n")
    assert msg.startswith("x.yaml:4: fitness.wieghts: unknown key")


def test_negative_population():
    msg = _err("population: -5\n")
    assert msg.startswith("x.yaml:1: population: expected a value >= 2, got -5")


def test_wrong_type():
    msg = _err("seed: 1\ngenerations: many\n")
    assert msg.startswith("x.yaml:2: generations: expected an integer, got 'many'")


def test_unknown_algorithm_and_task():
    assert "unknown algorithm 'pso'" in _err("algorithm: {name: pso}\n")
    assert "task.name: unknown task 'sit'" in _err("task:\n  name: sit\n")


def test_cross_checks():
    assert "population: nsga2 needs a multiple of 4" in _err(
        "population: 30\nalgorithm: {name: nsga2}\nfitness: {mode: multiobjective}\n")
    assert "needs algorithm.name nsga2" in _err("fitness: {mode: multiobjective}\n")
    assert "algorithm.lambda: must equal population" in _err(
        "population: 10\nalgorithm: {name: cmaes, lambda: 12}\n")


def test_broken_yaml():
    msg = _err("name: t\n  population: 3\n")
    assert msg.startswith("x.yaml:2: invalid YAML")


def test_missing_file(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        load_experiment(tmp_path / "nope.yaml")


def test_overrides_and_hash():
    cfg = parse_experiment("name: t\n", "x.yaml")
    d = apply_overrides(resolved_dict(cfg), {"generations": 99, "population": 8})
    cfg2 = ExperimentConfig.model_validate(d)
    assert cfg2.population == 8 and cfg2.generations == 99
    d3 = apply_overrides(resolved_dict(cfg), {"generations": 99})
    # generations does not change results: same hash; population does
    assert config_hash(ExperimentConfig.model_validate(d3)) == config_hash(cfg)
    assert config_hash(cfg2) != config_hash(cfg)


def test_unknown_key_suggests_the_close_one():
    msg = _err("algorithm:\n  name: ga\n  mutaton: {name: gaussian}\n")
    assert "did you mean 'mutation'?" in msg and "expected one of: crossover, cxpb" in msg
    msg = _err("encoding:\n  params: {n_intr: 3}\n")
    assert msg.startswith("x.yaml:2: encoding.params.n_intr: unknown key 'n_intr' "
                          "(did you mean 'n_inter'?")
    msg = _err("task:\n  name: reach\n  segmnt_s: 2\n")
    assert msg.startswith("x.yaml:3: task.segmnt_s: unknown key") and "'segment_s'" in msg
