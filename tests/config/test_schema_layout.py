"""The schema's own rules: models named *Config, one list of fitness term names."""
import typing

from genomes import ENCODINGS
from neuroevo.config import FITNESS_TERMS, FitnessConfig, experiment_json_schema
from neuroevo.evolution.fitness import METRIC_OF_TERM
from neuroevo.sim.tasks import TaskConfig

# Models defined outside neuroevo.config: the task models (neuroevo.sim.tasks) and
# each encoding's parameters (genomes).
FOREIGN = ({m.__name__ for m in typing.get_args(typing.get_args(TaskConfig)[0])}
           | {cls.Params.__name__ for cls in ENCODINGS.values()})


def test_schema_models_are_named_config():
    names = set(experiment_json_schema()["$defs"])
    bad = sorted(n for n in names - FOREIGN if not n.endswith("Config"))
    assert not bad, bad


def test_fitness_terms_have_one_source():
    # the order of the first six is a file format (arrays of terms in checkpoints); new
    # terms are appended
    assert FITNESS_TERMS[:6] == ("error", "overshoot", "desens", "effort", "pain", "contact")
    weights = experiment_json_schema()["$defs"]["FitnessWeightsConfig"]["properties"]
    assert tuple(weights) == FITNESS_TERMS
    objective = typing.get_args(typing.get_args(
        FitnessConfig.model_fields["objectives"].annotation)[0])[0]
    assert typing.get_args(objective) == FITNESS_TERMS
    assert tuple(METRIC_OF_TERM) == FITNESS_TERMS
    assert METRIC_OF_TERM["error"] == "error_rms" and METRIC_OF_TERM["pain"] == "pain"


def test_every_encoding_is_an_experiment_choice(encoding_name):
    """A registered encoding (genomes.ENCODINGS) can be named in an experiment, with its
    parameters' defaults, and the JSON schema (what an editor reads) offers it."""
    from neuroevo.config import resolve_encoding, validate_dict
    enc_schema = experiment_json_schema()["properties"]["encoding"]
    assert encoding_name in enc_schema["discriminator"]["mapping"]
    cfg = validate_dict({"encoding": {"name": encoding_name}})
    enc = resolve_encoding(cfg)
    assert enc.name == encoding_name
    assert enc.params == ENCODINGS[encoding_name].Params()
