"""The experiment config: the schema of an experiment YAML file, loading it, its error lines.

Modules:

- :mod:`~neuroevo.config.experiment`: :class:`ExperimentConfig` (the top-level keys),
  :func:`config_hash`, :data:`RESULT_NEUTRAL_KEYS`, the JSON schema;
- one module per section: :mod:`~neuroevo.config.fitness` (:data:`FITNESS_TERMS`,
  the one list of term names), :mod:`~neuroevo.config.algorithms` (algorithms and
  operators), :mod:`~neuroevo.config.backend` (backend, checkpoint),
  :mod:`~neuroevo.config.encoding` (one model per ``genomes.ENCODINGS`` entry);
  the task section is ``neuroevo.sim.tasks.TaskConfig``;
- :mod:`~neuroevo.config.load`: :func:`load_experiment`, :func:`parse_experiment`,
  :func:`validate_dict`, :func:`apply_overrides` and the checks that need the plant
  and the encoding (:func:`resolve_plant`, :func:`resolve_encoding`);
- :mod:`~neuroevo.config.yaml_errors`: a pydantic error -> ``FILE:LINE: key.path: message``.

Every schema model forbids unknown keys and is named ``*Config``.  The public
names are re-exported here: ``from neuroevo.config import load_experiment``.
"""
from neuroevo.config.algorithms import (AlgorithmConfig, BestSelectionConfig,
                                        BlendCrossoverConfig, CMAESConfig, CrossoverConfig,
                                        GAConfig, GaussianMutationConfig, MuPlusLambdaConfig,
                                        MutationConfig, NSGA2Config,
                                        PolynomialBoundedMutationConfig, SBXCrossoverConfig,
                                        SelectionConfig, TournamentSelectionConfig)
from neuroevo.config.backend import (BackendConfig, CheckpointConfig, DaskBackendConfig,
                                     LocalBackendConfig)
from neuroevo.config.encoding import EncodingConfig, encoding_params_dict
from neuroevo.config.experiment import (RESULT_NEUTRAL_KEYS, ExperimentConfig, config_hash,
                                        experiment_json_schema, resolved_dict)
from neuroevo.config.fitness import FITNESS_TERMS, FitnessConfig, FitnessWeightsConfig
from neuroevo.config.load import (apply_overrides, load_experiment, parse_experiment,
                                  resolve_encoding, resolve_plant, validate_dict)

__all__ = [
    "ExperimentConfig", "load_experiment", "parse_experiment", "validate_dict",
    "config_hash", "RESULT_NEUTRAL_KEYS", "apply_overrides", "FITNESS_TERMS",
    "resolve_plant", "resolve_encoding", "resolved_dict", "experiment_json_schema",
    "encoding_params_dict",
    "FitnessConfig", "FitnessWeightsConfig", "AlgorithmConfig", "GAConfig",
    "MuPlusLambdaConfig", "CMAESConfig", "NSGA2Config", "MutationConfig",
    "GaussianMutationConfig", "PolynomialBoundedMutationConfig", "CrossoverConfig",
    "BlendCrossoverConfig", "SBXCrossoverConfig", "SelectionConfig",
    "TournamentSelectionConfig", "BestSelectionConfig", "BackendConfig",
    "LocalBackendConfig", "DaskBackendConfig", "CheckpointConfig", "EncodingConfig",
]
