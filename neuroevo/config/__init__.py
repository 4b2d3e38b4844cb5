"""The experiment schema: one strict pydantic v2 model of an experiment YAML.

Every model forbids unknown keys (``extra="forbid"``).  Defaults are filled in;
``ExperimentConfig.model_dump(mode="json")`` is the *resolved* config that a run
saves beside itself (``config.resolved.yaml`` and ``config.resolved.json``).

Top-level keys (all optional; the embedded defaults give a small hold run)::

    name: demo                     # experiment name (run folder default runs/<name>)
    seed: 0                        # master seed, >= 0
    population: 40                 # individuals per generation
    generations: 20                # evaluated generations (generation 0 = initial population)
    plant: {}                      # overrides of plant.PlantParams (flat keys, units in names)
    encoding: {name: direct, params: {...}}   # one model per genomes.ENCODINGS entry (its Params)
    task: {name: hold, ...}        # neuroevo.sim.tasks.TaskConfig (discriminated on name)
    fitness: {mode: weighted, weights: {error: 1.0, ...}}   # or multiobjective + objectives
    algorithm: {name: ga, ...}     # ga | mu_plus_lambda | cmaes | nsga2, operators by name;
                                   # engine: deap (default) | numpy (vectorised variation)
    checkpoint: {interval: 1, keep: 3}
    backend: {name: local, threads: null}   # or {name: dask, scheduler, workers, batch_size}
    output: null                   # run folder; default runs/<name>
    initial_genomes: null          # genome/population file seeding generation 0 (e.g. a best_genome.json)

Loading (:func:`load_experiment`) uses ``yaml.compose`` / ``yaml.safe_load`` only;
a validation error is turned into one line
``FILE:LINE: key.path: what was expected`` (the line found by walking the
composed YAML node tree along the pydantic error location) and raised as
:class:`core.errors.UserError`.

Keys that do not change results (``RESULT_NEUTRAL_KEYS``: generations, output,
backend, description, checkpoint, name) are left out of :func:`config_hash`, so
they may change between a run and its resume.

Units: ``sigma`` of Gaussian mutation and of CMA-ES is a fraction of each gene's
range ``upper - lower`` (CMA-ES works in the unit cube, see ``neuroevo.evolution.algorithms``).
"""
from __future__ import annotations

import hashlib
import json
import pathlib
import re
from typing import Annotated, Any, Literal, Optional, Union

import yaml
from pydantic import (BaseModel, ConfigDict, Field, ValidationError,
                      model_validator)

from core.errors import UserError

__all__ = [
    "ExperimentConfig", "load_experiment", "parse_experiment", "validate_dict",
    "config_hash", "RESULT_NEUTRAL_KEYS", "apply_overrides", "FITNESS_TERMS",
    "resolve_plant", "resolve_encoding", "resolved_dict", "experiment_json_schema",
]

#: Fitness terms, in the order used for arrays of terms ``(n_pop, n_terms)``.
FITNESS_TERMS = ("error", "overshoot", "desens", "effort", "pain", "contact")


Engine = Annotated[Literal["deap", "numpy"], Field(
    description="deap: DEAP's operators on Python lists (Python random); numpy: the "
    "same formulas vectorised over the population (numpy Generator), for large populations")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# ---------------------------------------------------------------------------
# task: the closed-loop engineer's discriminated union, or a placeholder
# ---------------------------------------------------------------------------
try:  # pragma: no cover - depends on what has landed
    from neuroevo.sim.tasks import TaskConfig as _TaskConfig  # type: ignore
    _HAVE_TASKS = True
except Exception:  # noqa: BLE001 - fall back until neuroevo.sim.tasks lands
    _HAVE_TASKS = False

    class _PlaceholderTask(BaseModel):
        """Placeholder until ``neuroevo.sim.tasks.TaskConfig`` exists."""
        model_config = ConfigDict(extra="allow", frozen=True)
        name: Literal["hold", "reach", "track", "perturb", "withdraw"] = "hold"

    _TaskConfig = _PlaceholderTask  # type: ignore


def _default_task():
    try:
        from pydantic import TypeAdapter
        return TypeAdapter(_TaskConfig).validate_python({"name": "hold"})
    except Exception:  # noqa: BLE001
        return _TaskConfig.model_validate({"name": "hold"})  # type: ignore[union-attr]


# ---------------------------------------------------------------------------
# encoding
# ---------------------------------------------------------------------------
class _AnyEncoding(_Strict):
    """Controller encoding: a name from ``genomes.ENCODINGS`` and its parameters
    (used only when the genomes package cannot be imported)."""
    name: str = "direct"
    params: dict[str, Any] = Field(default_factory=dict)


def _encoding_models() -> list:
    """One model per registered encoding: ``{name: Literal[name], params: cls.Params}``.

    So the experiment schema (and an editor) knows every encoding's parameters,
    and a bad parameter is reported with its YAML line like any other key.
    """
    try:
        from genomes import ENCODINGS
    except Exception:  # noqa: BLE001 - genomes unavailable: free-form params
        return []
    from pydantic import create_model
    models = []
    for name, cls in sorted(ENCODINGS.items()):
        params_model = getattr(cls, "Params", None)
        if params_model is None:
            continue
        models.append(create_model(
            f"Encoding_{name}", __config__=ConfigDict(extra="forbid", frozen=True),
            __doc__=f"The {name!r} encoding (genomes.ENCODINGS) and its parameters.",
            name=(Literal[name], ...),
            params=(params_model, Field(default_factory=params_model))))
    return models


def _encoding_default_name(v):
    """``encoding:`` without ``name`` means the direct encoding."""
    if isinstance(v, dict) and "name" not in v:
        return {"name": "direct", **v}
    return v


_ENC_MODELS = _encoding_models()
if _ENC_MODELS:
    from pydantic import BeforeValidator
    EncodingConfig = Annotated[Union[tuple(_ENC_MODELS)], Field(discriminator="name"),
                               BeforeValidator(_encoding_default_name)]

    def _default_encoding():
        names = [m.model_fields["name"].annotation.__args__[0] for m in _ENC_MODELS]
        i = names.index("direct") if "direct" in names else 0
        return _ENC_MODELS[i].model_validate({"name": names[i]})
else:  # pragma: no cover - only without the genomes package
    EncodingConfig = _AnyEncoding  # type: ignore[misc]

    def _default_encoding():
        return _AnyEncoding()


def encoding_params_dict(cfg) -> dict:
    """The encoding parameters of a config as a plain dict."""
    p = cfg.encoding.params
    return p.model_dump(mode="json") if isinstance(p, BaseModel) else dict(p)


# ---------------------------------------------------------------------------
# fitness
# ---------------------------------------------------------------------------
class FitnessWeights(_Strict):
    """Weights of the fitness terms (each the mean over episodes), all >= 0.

    error: RMS angle error after the settling window [rad];
    overshoot [rad]; desens: desensitization integral [-]; effort [-];
    pain: nociceptor integral [-]; contact: obstacle contact (withdraw) [-].
    """
    error: float = Field(1.0, ge=0)
    overshoot: float = Field(0.0, ge=0)
    desens: float = Field(0.5, ge=0)
    effort: float = Field(0.01, ge=0)
    pain: float = Field(0.1, ge=0)
    contact: float = Field(0.0, ge=0)


TermName = Literal["error", "overshoot", "desens", "effort", "pain", "contact"]


class FitnessConfig(_Strict):
    """How episode metrics become fitness (always minimised).

    ``weighted``: cost = sum_t weight_t * term_t.  ``multiobjective``: the terms
    listed in ``objectives`` (default: every term with a non-zero weight) are
    separate objectives (NSGA-II only).
    """
    mode: Literal["weighted", "multiobjective"] = "weighted"
    weights: FitnessWeights = Field(default_factory=FitnessWeights)
    objectives: Optional[list[TermName]] = None

    @model_validator(mode="after")
    def _check(self):
        if self.objectives is not None:
            if len(self.objectives) < 1:
                raise ValueError("objectives: give at least one term")
            if len(set(self.objectives)) != len(self.objectives):
                raise ValueError("objectives: a term is listed twice")
        return self

    def objective_terms(self) -> tuple[str, ...]:
        """Objective names for multiobjective mode (in FITNESS_TERMS order if defaulted)."""
        if self.objectives is not None:
            return tuple(self.objectives)
        w = self.weights
        return tuple(t for t in FITNESS_TERMS if getattr(w, t) > 0) or ("error",)


# ---------------------------------------------------------------------------
# operators
# ---------------------------------------------------------------------------
class GaussianMutation(_Strict):
    """deap.tools.mutGaussian; sigma as a fraction of each gene's range."""
    name: Literal["gaussian"]
    sigma: float = Field(0.1, gt=0)
    indpb: float = Field(0.1, gt=0, le=1)


class PolynomialBoundedMutation(_Strict):
    """deap.tools.mutPolynomialBounded within the encoding's bounds."""
    name: Literal["polynomial_bounded"]
    eta: float = Field(20.0, gt=0)
    indpb: float = Field(0.1, gt=0, le=1)


Mutation = Annotated[Union[GaussianMutation, PolynomialBoundedMutation],
                     Field(discriminator="name")]


class BlendCrossover(_Strict):
    """deap.tools.cxBlend (then clipped to the bounds)."""
    name: Literal["blend"]
    alpha: float = Field(0.5, ge=0)


class SBXCrossover(_Strict):
    """deap.tools.cxSimulatedBinaryBounded within the encoding's bounds."""
    name: Literal["sbx"]
    eta: float = Field(15.0, gt=0)


Crossover = Annotated[Union[BlendCrossover, SBXCrossover], Field(discriminator="name")]


class TournamentSelection(_Strict):
    """deap.tools.selTournament."""
    name: Literal["tournament"]
    size: int = Field(3, ge=1)


class BestSelection(_Strict):
    """deap.tools.selBest (truncation; the classic (mu + lambda) survivor selection)."""
    name: Literal["best"]


Selection = Annotated[Union[TournamentSelection, BestSelection], Field(discriminator="name")]


def _mut_default():
    return GaussianMutation(name="gaussian")


def _cx_default():
    return BlendCrossover(name="blend")


def _sel_default():
    return TournamentSelection(name="tournament")


class GAConfig(_Strict):
    """Generational GA: elitism, tournament selection, crossover (prob cxpb) then mutation (prob mutpb)."""
    name: Literal["ga"]
    selection: Selection = Field(default_factory=_sel_default)
    crossover: Crossover = Field(default_factory=_cx_default)
    mutation: Mutation = Field(default_factory=_mut_default)
    cxpb: float = Field(0.7, ge=0, le=1)
    mutpb: float = Field(0.9, ge=0, le=1)
    elitism: int = Field(1, ge=0)
    hall_of_fame: int = Field(5, ge=1)
    engine: Engine = "deap"


class MuPlusLambdaConfig(_Strict):
    """(mu + lambda): mu = population; lambda offspring by varOr; cxpb + mutpb <= 1.

    ``selection`` picks the survivors from parents + offspring (default best).
    """
    name: Literal["mu_plus_lambda"]
    lambda_: Optional[int] = Field(None, alias="lambda", ge=1)
    selection: Selection = Field(default_factory=lambda: BestSelection(name="best"))
    crossover: Crossover = Field(default_factory=_cx_default)
    mutation: Mutation = Field(default_factory=_mut_default)
    cxpb: float = Field(0.5, ge=0, le=1)
    mutpb: float = Field(0.5, ge=0, le=1)
    hall_of_fame: int = Field(5, ge=1)
    engine: Engine = "deap"

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="after")
    def _check(self):
        if self.cxpb + self.mutpb > 1.0:
            raise ValueError("cxpb + mutpb must be <= 1")
        return self


class CMAESConfig(_Strict):
    """CMA-ES (deap.cma.Strategy) in the unit cube of the gene bounds.

    ``sigma``: initial step as a fraction of each gene's range; ``lambda``:
    samples per generation (default: ``population``; if given it must equal it);
    ``mu``: parents (default lambda // 2).
    """
    name: Literal["cmaes"]
    sigma: float = Field(0.3, gt=0)
    lambda_: Optional[int] = Field(None, alias="lambda", ge=2)
    mu: Optional[int] = Field(None, ge=1)
    hall_of_fame: int = Field(5, ge=1)

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class NSGA2Config(_Strict):
    """NSGA-II: selTournamentDCD parents, varAnd offspring, selNSGA2 survivors."""
    name: Literal["nsga2"]
    crossover: Crossover = Field(default_factory=lambda: SBXCrossover(name="sbx"))
    mutation: Mutation = Field(default_factory=lambda: PolynomialBoundedMutation(
        name="polynomial_bounded"))
    cxpb: float = Field(0.9, ge=0, le=1)
    mutpb: float = Field(0.9, ge=0, le=1)
    hall_of_fame: int = Field(5, ge=1)
    engine: Engine = "deap"


Algorithm = Annotated[Union[GAConfig, MuPlusLambdaConfig, CMAESConfig, NSGA2Config],
                      Field(discriminator="name")]


# ---------------------------------------------------------------------------
# checkpoint, backend
# ---------------------------------------------------------------------------
class CheckpointConfig(_Strict):
    """A checkpoint after every ``interval`` generations (and the last); the newest ``keep`` are kept."""
    interval: int = Field(1, ge=1)
    keep: int = Field(3, ge=1)


class LocalBackend(_Strict):
    """The numba kernel in this process; ``threads``: numba threads (null: all cores)."""
    name: Literal["local"]
    threads: Optional[int] = Field(None, ge=1)


class DaskBackend(_Strict):
    """dask.distributed: ``scheduler`` address (tcp://HOST:PORT) or a LocalCluster of ``workers``."""
    name: Literal["dask"]
    scheduler: Optional[str] = None
    workers: int = Field(2, ge=1)
    threads_per_worker: int = Field(1, ge=1)
    batch_size: Optional[int] = Field(None, ge=1)


Backend = Annotated[Union[LocalBackend, DaskBackend], Field(discriminator="name")]


# ---------------------------------------------------------------------------
# the experiment
# ---------------------------------------------------------------------------
class ExperimentConfig(_Strict):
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
    encoding: EncodingConfig = Field(default_factory=_default_encoding)  # type: ignore[valid-type]
    task: _TaskConfig = Field(default_factory=_default_task)  # type: ignore[valid-type]
    fitness: FitnessConfig = Field(default_factory=FitnessConfig)
    algorithm: Algorithm = Field(default_factory=lambda: GAConfig(name="ga"))
    checkpoint: CheckpointConfig = Field(default_factory=CheckpointConfig)
    backend: Backend = Field(default_factory=lambda: LocalBackend(name="local"))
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


# ---------------------------------------------------------------------------
# error messages: pydantic location -> YAML line
# ---------------------------------------------------------------------------
def _node_at(root, loc):
    """Walk the composed YAML tree along ``loc``.

    Returns ``(node, key_node, path)`` where ``node`` is the deepest node found,
    ``key_node`` the mapping key that led to it (or None) and ``path`` the
    elements of ``loc`` that matched keys/indices (union tags are skipped).
    """
    node, key_node, path = root, None, []
    for el in loc:
        if isinstance(node, yaml.MappingNode):
            hit = None
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == str(el):
                    hit = (k, v)
            if hit is None:
                if isinstance(el, str) and _is_union_tag(node, el):
                    continue
                path.append(str(el))
                return node, key_node, path, False
            key_node, node = hit
            path.append(str(el))
        elif isinstance(node, yaml.SequenceNode) and isinstance(el, int):
            if el >= len(node.value):
                path.append(str(el))
                return node, key_node, path, False
            node, key_node = node.value[el], None
            path.append(str(el))
        else:
            if isinstance(el, str) and node is not None and _is_union_tag(node, el):
                continue
            path.append(str(el))
            return node, key_node, path, False
    return node, key_node, path, True


_UNION_TAGS: Optional[frozenset] = None


def _union_tags() -> frozenset:
    """Every tag of every tagged union in the schema (names pydantic puts in error locations)."""
    global _UNION_TAGS
    if _UNION_TAGS is None:
        tags = set()

        def walk(node):
            if isinstance(node, dict):
                tags.update(node.get("discriminator", {}).get("mapping", {}))
                for v in node.values():
                    walk(v)
            elif isinstance(node, list):
                for v in node:
                    walk(v)
        walk(experiment_json_schema())
        _UNION_TAGS = frozenset(tags)
    return _UNION_TAGS


def _is_union_tag(node, el) -> bool:
    """True if ``el`` is the value of this mapping's ``name`` key (a pydantic union tag),
    or a union tag the mapping does not name (a default inserted before validation)."""
    if isinstance(node, yaml.MappingNode) and not any(
            isinstance(k, yaml.ScalarNode) and k.value == "name" for k, _ in node.value):
        return el in _union_tags()
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            if isinstance(k, yaml.ScalarNode) and k.value == "name" and \
                    isinstance(v, yaml.ScalarNode) and v.value == el:
                return True
        return False
    return False


_TAG_MEMBERS = {
    "function-after", "function-before", "function-wrap", "function-plain",
}


def _clean_loc(loc, data) -> list:
    """Drop the union tags pydantic puts in error locations (walking the plain data)."""
    out, cur = [], data
    for el in loc:
        if isinstance(cur, dict):
            if el in cur:
                out.append(el)
                cur = cur[el]
                continue
            if isinstance(el, str) and (cur.get("name") == el or el in _TAG_MEMBERS
                                        or el.startswith(("tagged-union", "function-"))
                                        or ("name" not in cur and el in _union_tags())):
                continue
            out.append(el)
            cur = None
        elif isinstance(cur, list) and isinstance(el, int) and el < len(cur):
            out.append(el)
            cur = cur[el]
        else:
            if isinstance(el, str) and (el in _TAG_MEMBERS or el.startswith("function-")):
                continue
            out.append(el)
            cur = None
    return out


_KIND = {"mutation": "operator", "crossover": "operator", "selection": "operator",
         "algorithm": "algorithm", "backend": "backend", "task": "task", "encoding": "encoding"}


def _describe(err: dict, kind: str = "name") -> str:
    """What was expected, for one pydantic error dict."""
    t, ctx, inp = err["type"], err.get("ctx", {}) or {}, err.get("input")
    if t == "union_tag_invalid":
        tags = ctx.get("expected_tags", "")
        tags = ", ".join(s.strip().strip("'") for s in str(tags).split(","))
        return f"unknown {kind} {ctx.get('tag')!r} (expected one of: {tags})"
    if t == "union_tag_not_found":
        return "missing key 'name'"
    if t == "extra_forbidden":
        return "unknown key"
    if t == "missing":
        return "missing required key"
    if t in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
              "less_than_equal": "<="}[t]
        bound = ctx.get({"greater_than": "gt", "greater_than_equal": "ge", "less_than": "lt",
                         "less_than_equal": "le"}[t])
        if isinstance(bound, float) and bound.is_integer() and abs(bound) < 1e15:
            bound = int(bound)
        return f"expected a value {op} {bound}, got {inp!r}"
    if t in ("int_type", "int_parsing", "int_from_float"):
        return f"expected an integer, got {inp!r}"
    if t in ("float_type", "float_parsing"):
        return f"expected a number, got {inp!r}"
    if t in ("bool_type", "bool_parsing"):
        return f"expected true or false, got {inp!r}"
    if t in ("string_type",):
        return f"expected a string, got {inp!r}"
    if t in ("dict_type", "model_type", "model_attributes_type"):
        return f"expected a mapping, got {inp!r}"
    if t in ("list_type",):
        return f"expected a list, got {inp!r}"
    if t == "literal_error":
        return f"expected one of: {ctx.get('expected')}, got {inp!r}"
    if t == "string_pattern_mismatch":
        return f"expected letters, digits, '_', '.' or '-', got {inp!r}"
    if t == "string_too_short":
        return "expected a non-empty string"
    if t == "value_error":
        msg = str(ctx.get("error", err.get("msg", "")))
        return msg
    return err.get("msg", t)


def _format_error(err: dict, data, root, source: str) -> str:
    loc = list(err["loc"])
    if err["type"] == "union_tag_invalid":
        loc = loc + ["name"]
    loc = _clean_loc(loc, data)
    kind = _KIND.get(str(loc[-2]), "name") if len(loc) >= 2 else "name"
    desc = _describe(err, kind)
    # a value_error raised by a cross-check names its own key path: "key.path: message"
    m = re.match(r"^([A-Za-z_][\w.]*): (.*)$", desc) if err["type"] == "value_error" else None
    if m:
        prefix = [p for p in m.group(1).split(".")]
        loc = (loc + prefix) if loc else prefix
        desc = m.group(2)
    if err["type"] == "extra_forbidden" and loc:
        desc = f"unknown key {str(loc[-1])!r}" + _allowed_keys_hint(loc, data)
    line = _line_of(root, loc)
    path = ".".join(str(p) for p in loc) or "(top level)"
    where = f"{source}:{line}" if line is not None else source
    return f"{where}: {path}: {desc}"


def _allowed_keys_hint(loc, data) -> str:
    """`` (did you mean 'x'? expected one of: ...)`` for an unknown key at ``loc``."""
    import difflib
    try:
        schema = experiment_json_schema()
        defs = schema.get("$defs", {})

        def resolve(node):
            while isinstance(node, dict) and "$ref" in node:
                node = defs[node["$ref"].split("/")[-1]]
            return node

        node, cur = resolve(schema), data
        for key in loc[:-1]:
            node = resolve(node.get("properties", {}).get(str(key), {}))
            cur = cur.get(key) if isinstance(cur, dict) else None
            members = node.get("oneOf") or node.get("anyOf")
            if members:                      # a tagged union: the member named by 'name'
                tag = cur.get("name") if isinstance(cur, dict) else None
                mapping = node.get("discriminator", {}).get("mapping", {})
                if tag in mapping:
                    node = resolve({"$ref": mapping[tag]})
                else:
                    node = next((resolve(m) for m in members if "properties" in resolve(m)), {})
        keys = sorted(node.get("properties", {}))
    except Exception:  # noqa: BLE001 - a hint only
        return ""
    if not keys:
        return ""
    close = difflib.get_close_matches(str(loc[-1]), keys, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f" ({hint}expected one of: {', '.join(keys)})"


def _line_of(root, loc) -> Optional[int]:
    """1-based line of the YAML node at ``loc`` (or of the deepest existing parent)."""
    if root is None:
        return None
    node, key_node, _, found = _node_at(root, loc)
    if found:
        mark = (key_node or node).start_mark
        if node is not None and isinstance(node, yaml.ScalarNode):
            mark = node.start_mark
        return mark.line + 1
    if key_node is not None:
        return key_node.start_mark.line + 1
    return node.start_mark.line + 1 if node is not None else None


def validate_dict(data: Any, source: str = "<config>", root=None) -> ExperimentConfig:
    """Validate plain data (already loaded) into an ExperimentConfig, or raise UserError."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"{source}:1: (top level): expected a mapping of keys, "
                        f"got {type(data).__name__}")
    try:
        cfg = ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        errs = exc.errors(include_url=False)
        msg = _format_error(errs[0], data, root, source)
        if len(errs) > 1:
            msg += f" (and {len(errs) - 1} more error{'s' if len(errs) > 2 else ''})"
        raise UserError(msg) from None
    _check_plant(cfg, source, root)
    _check_encoding(cfg, source, root)
    return cfg


def parse_experiment(text: str, source: str = "<config>") -> ExperimentConfig:
    """Parse YAML text (safe loader only) and validate it."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        line = f":{mark.line + 1}" if mark is not None else ""
        raise UserError(f"{source}{line}: invalid YAML: {problem}") from None
    return validate_dict(data, source, root)


def load_experiment(path: str | pathlib.Path, overrides: Optional[dict] = None
                    ) -> ExperimentConfig:
    """Read and validate an experiment file; ``overrides`` (dotted keys) are applied first."""
    p = pathlib.Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise UserError(f"{path}: is a folder, expected an experiment YAML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read: {exc}") from None
    if not overrides:
        return parse_experiment(text, str(path))
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        return parse_experiment(text, str(path))  # raises the YAML error
    data = apply_overrides(data if data is not None else {}, overrides)
    return validate_dict(data, str(path), root)


def apply_overrides(data: dict, overrides: dict) -> dict:
    """Return a copy of ``data`` with dotted-key overrides set (``{"task.n_episodes": 1}``)."""
    if not isinstance(data, dict):
        raise UserError("(top level): expected a mapping of keys")
    out = json.loads(json.dumps(data))
    defaults = None
    for key, value in overrides.items():
        parts = key.split(".")
        cur = out
        for depth, part in enumerate(parts[:-1]):
            nxt = cur.get(part)
            if not isinstance(nxt, dict):
                nxt = {}
                if depth == 0:   # a section the file leaves out: start from its defaults
                    if defaults is None:
                        defaults = resolved_dict(ExperimentConfig())
                    sec = defaults.get(part)
                    nxt = json.loads(json.dumps(sec)) if isinstance(sec, dict) else {}
                cur[part] = nxt
            cur = nxt
        cur[parts[-1]] = value
    return out


# ---------------------------------------------------------------------------
# cross-package checks: plant overrides, encoding name
# ---------------------------------------------------------------------------
def resolve_plant(cfg: ExperimentConfig):
    """``plant.PlantParams`` of the config (defaults + overrides). Raises UserError."""
    return _check_plant(cfg, "<config>", None)


def _check_plant(cfg: ExperimentConfig, source: str, root):
    try:
        from plant import PlantParams  # noqa: WPS433
    except ImportError:
        return None
    try:
        err_cls = __import__("plant", fromlist=["PlantParamsError"]).PlantParamsError
    except AttributeError:
        err_cls = ValueError
    try:
        return PlantParams.from_dict(dict(cfg.plant))
    except (err_cls, ValueError, TypeError, KeyError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        key = getattr(exc, "key", None)
        if key is None:
            for k in sorted(cfg.plant, key=len, reverse=True):
                if k in msg:
                    key = k
                    break
        if key is None:
            m = re.match(r"^'?([A-Za-z_]\w*)'?:", msg)
            key = m.group(1) if m else None
        if key is not None:
            for pre in (f"'{key}':", f"{key}:"):
                at = msg.find(pre)
                if at >= 0:
                    msg = msg[at + len(pre):].strip()
                    break
        loc = ["plant", key] if key else ["plant"]
        line = _line_of(root, loc)
        where = f"{source}:{line}" if line is not None else source
        raise UserError(f"{where}: {'.'.join(loc)}: {msg}") from None


def resolve_encoding(cfg: ExperimentConfig, plant_params=None):
    """The encoding object of the config (``genomes.make_encoding``). Raises UserError."""
    return _check_encoding(cfg, "<config>", None, plant_params, build=True)


def _check_encoding(cfg, source, root, plant_params=None, build=False):
    try:
        import genomes  # noqa: WPS433
        registry = genomes.ENCODINGS
        make = genomes.make_encoding
    except (ImportError, AttributeError):
        return None
    name = cfg.encoding.name
    if name not in registry:
        line = _line_of(root, ["encoding", "name"])
        where = f"{source}:{line}" if line is not None else source
        raise UserError(f"{where}: encoding.name: unknown encoding {name!r} "
                        f"(expected one of: {', '.join(sorted(registry))})")
    try:
        enc = make(name, **encoding_params_dict(cfg))
    except UserError as exc:
        msg = str(exc).strip().splitlines()[0]
        msg = re.sub(r"^encoding '[^']*':\s*", "", msg)
        m = re.match(r"^([A-Za-z_]\w*(?:\.\w+)*): (.*)$", msg)
        loc = ["encoding", "params"] + (m.group(1).split(".") if m else [])
        msg = m.group(2) if m else msg
        line = _line_of(root, loc)
        where = f"{source}:{line}" if line is not None else source
        raise UserError(f"{where}: {'.'.join(loc)}: {msg}") from None
    except (ValueError, TypeError, KeyError, ValidationError) as exc:
        if isinstance(exc, ValidationError):
            e = exc.errors(include_url=False)[0]
            key = ".".join(str(x) for x in e["loc"])
            loc = ["encoding", "params"] + [str(x) for x in e["loc"]]
            msg = f"{key}: {_describe(e)}" if key else _describe(e)
            msg = _describe(e)
        else:
            msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            loc = ["encoding", "params"]
        line = _line_of(root, loc)
        where = f"{source}:{line}" if line is not None else source
        raise UserError(f"{where}: {'.'.join(loc)}: {msg}") from None
    _check_n_mu(cfg, enc, plant_params, source, root)
    return enc


def _check_n_mu(cfg, enc, plant_params, source, root):
    """The encoding's motoneurons must match the plant's motor units (one per unit)."""
    if plant_params is None:
        try:
            plant_params = _check_plant(cfg, source, root)
        except UserError:
            return
    n_enc = getattr(getattr(enc, "params", None), "n_mu", None)
    n_plant = getattr(plant_params, "n_mu", None)
    if n_enc is not None and n_plant is not None and int(n_enc) != int(n_plant):
        where_loc = ["encoding", "params", "n_mu"]
        line = _line_of(root, where_loc) or _line_of(root, ["encoding"])
        where = f"{source}:{line}" if line is not None else source
        raise UserError(f"{where}: encoding.params.n_mu: must equal the plant's motor units "
                        f"({n_plant}, from its mix), got {n_enc}")
