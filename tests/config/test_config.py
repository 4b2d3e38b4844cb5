"""The experiment schema: defaults, strictness, error lines, hashing, JSON Schema."""
import pathlib

import pytest

from neuroevo.config import (ExperimentConfig, config_hash,
                             load_experiment, parse_experiment, resolved_dict, apply_overrides)
from neuroevo.errors import UserError

ROOT = pathlib.Path(__file__).resolve().parents[2]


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


# ---- any input: a config or one UserError line, never another exception ------------
from hypothesis import given, settings, strategies as st  # noqa: E402

_KEYS = ["name", "seed", "population", "generations", "plant", "encoding", "task", "fitness",
         "algorithm", "checkpoint", "backend", "output", "mode", "weights", "error", "sigma",
         "mutation", "crossover", "selection", "params", "n_inter", "episodes", "duration_s",
         "lambda", "elitism", "engine", "interval", "mass_kg", "k_w", "objectives", "bogus"]
_NAMES = ["ga", "cmaes", "nsga2", "mu_plus_lambda", "gaussian", "sbx", "blend", "tournament",
          "hold", "reach", "direct", "local", "dask", "numpy", "weighted", "xyz"]
_scalar = st.one_of(st.none(), st.booleans(), st.integers(-5, 5000),
                    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(_NAMES),
                    st.text(max_size=5))
_value = st.recursive(_scalar, lambda c: st.one_of(
    st.lists(c, max_size=3), st.dictionaries(st.sampled_from(_KEYS), c, max_size=4)),
    max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.sampled_from(_KEYS), _value, max_size=6))
def test_any_input_gives_config_or_one_line_error(data):
    from neuroevo.config import validate_dict
    try:
        validate_dict(data, "h.yaml")
    except UserError as exc:
        msg = str(exc)
        assert msg.startswith("h.yaml") and "\n" not in msg and len(msg) < 2000


@settings(max_examples=200, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("abc:- \n\t{}[],'\"&*!|>#%@`0123.\x00\u00e9")),
               max_size=60))
def test_any_yaml_text_gives_config_or_one_line_error(text):
    try:
        parse_experiment(text, "h.yaml")
    except UserError as exc:
        assert str(exc).startswith("h.yaml") and "\n" not in str(exc)
