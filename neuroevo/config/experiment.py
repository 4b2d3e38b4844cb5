"""The experiment: one strict pydantic v2 model of an experiment YAML file.

Every model forbids unknown keys (``extra="forbid"``).  Defaults are filled in;
``ExperimentConfig.model_dump(mode="json")`` is the *resolved* config that a run
saves beside itself (``config.resolved.yaml`` and ``config.resolved.json``).

Top-level keys (all optional; the embedded defaults give a small hold run)::

    name: demo                     # experiment name (run folder default runs/<name>)
    seed: 0                        # master seed, >= 0
    population: 40                 # individuals per generation
    generations: 20                # evaluated generations (generation 0 = initial population)
    plant: {}                      # overrides of plant.PlantParams (flat keys, units in names)
    encoding: {name: direct, params: {...}}   # config.encoding: one model per genomes.ENCODINGS entry
    task: {name: hold, ...}        # neuroevo.sim.tasks.TaskConfig (discriminated on name)
    fitness: {mode: weighted, weights: {error: 1.0, ...}}   # config.fitness
    algorithm: {name: ga, ...}     # config.algorithms: ga | mu_plus_lambda | cmaes | nsga2
    checkpoint: {interval: 1, keep: 3}                     # config.backend
    backend: {name: local, threads: null}   # or {name: dask, scheduler, workers, batch_size}
    output: null                   # run folder; default runs/<name>
    initial_genomes: null          # genome/population file seeding generation 0 (e.g. a best_genome.json)

Keys that do not change results (:data:`RESULT_NEUTRAL_KEYS`: generations, output,
backend, description, checkpoint, name) are left out of :func:`config_hash`, so
they may change between a run and its resume.

The task schema lives beside the episode generator in ``neuroevo.sim.tasks``
(one model per task), so ``config`` sits above ``sim`` in the import order.
"""
from __future__ import annotations

import hashlib
import json
from typing import Optional, Union

from pydantic import ConfigDict, Field, TypeAdapter, model_validator

from neuroevo.config.algorithms import AlgorithmConfig, GAConfig
from neuroevo.config.backend import BackendConfig, CheckpointConfig, LocalBackendConfig
from neuroevo.config.base import StrictModel
from neuroevo.config.encoding import EncodingConfig, default_encoding
from neuroevo.config.fitness import FitnessConfig
from neuroevo.sim.tasks import TaskConfig

__all__ = ["ExperimentConfig", "RESULT_NEUTRAL_KEYS", "resolved_dict", "config_hash",
           "experiment_json_schema"]


def _default_task():
    return TypeAdapter(TaskConfig).validate_python({"name": "hold"})


class ExperimentConfig(StrictModel):
    """One experiment. See the module docstring for the keys."""
    model_config = ConfigDict(extra="forbid", frozen=True,
                              title="neuroevo experiment",
                              json_schema_extra={"$id": "neuroevo-experiment"})

    name: str = Field("experiment", min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    seed: int = Field(0, ge=0, lt=2**63)
    population: int = Field(40, ge=2)
    generations: int = Field(20, ge=1)
    plant: dict[str, Union[float, int, bool, str]] = Field(
        default_factory=dict, description="overrides of plant.PlantParams (flat keys)")
    encoding: EncodingConfig = Field(default_factory=default_encoding)  # type: ignore[valid-type]
    task: TaskConfig = Field(default_factory=_default_task)  # type: ignore[valid-type]
    fitness: FitnessConfig = Field(default_factory=FitnessConfig)
    algorithm: AlgorithmConfig = Field(default_factory=lambda: GAConfig(name="ga"))
    checkpoint: CheckpointConfig = Field(default_factory=CheckpointConfig)
    backend: BackendConfig = Field(default_factory=lambda: LocalBackendConfig(name="local"))
    output: Optional[str] = Field(None, description="run folder (default runs/<name>)")
    initial_genomes: Optional[str] = Field(
        None, description="genome or population file (genomes.io) of the experiment's encoding: "
                          "its genomes replace the first rows of the initial population")

    @model_validator(mode="after")
    def _cross_checks(self):
        alg = self.algorithm
        if self.fitness.mode == "multiobjective" and alg.name != "nsga2":
            raise ValueError("fitness.mode: multiobjective needs algorithm.name nsga2")
        if alg.name == "nsga2" and self.fitness.mode != "multiobjective":
            raise ValueError("algorithm.name: nsga2 needs fitness.mode multiobjective")
        if alg.name == "nsga2" and self.population % 4 != 0:
            raise ValueError(f"population: nsga2 needs a multiple of 4, got {self.population}")
        if alg.name == "ga" and alg.elitism >= self.population:
            raise ValueError(f"algorithm.elitism: must be < population ({self.population}), "
                             f"got {alg.elitism}")
        if alg.name == "cmaes":
            if alg.lambda_ is not None and alg.lambda_ != self.population:
                raise ValueError(f"algorithm.lambda: must equal population ({self.population}), "
                                 f"got {alg.lambda_}")
            mu = alg.mu if alg.mu is not None else self.population // 2
            if not 1 <= mu <= self.population:
                raise ValueError(f"algorithm.mu: must be in 1..population ({self.population}), "
                                 f"got {mu}")
        return self

    @property
    def run_dir(self) -> str:
        """Run folder (relative to the working directory unless absolute)."""
        return self.output if self.output else f"runs/{self.name}"


#: Keys that may differ between a run and its resume without changing results.
RESULT_NEUTRAL_KEYS = ("generations", "output", "backend", "description", "checkpoint", "name")


def resolved_dict(cfg: ExperimentConfig) -> dict:
    """The resolved config as plain JSON data (aliases, e.g. ``lambda``, as in YAML)."""
    return cfg.model_dump(mode="json", by_alias=True)


def config_hash(cfg: ExperimentConfig | dict) -> str:
    """sha256 of the canonical JSON of the resolved config, without RESULT_NEUTRAL_KEYS."""
    d = resolved_dict(cfg) if isinstance(cfg, ExperimentConfig) else dict(cfg)
    d = {k: v for k, v in d.items() if k not in RESULT_NEUTRAL_KEYS}
    text = json.dumps(d, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def experiment_json_schema() -> dict:
    """JSON Schema of the experiment file (what ``neuroevo schema`` prints)."""
    schema = ExperimentConfig.model_json_schema(by_alias=True)
    schema["$schema"] = "http://json-schema.org/draft-07/schema#"
    return schema
