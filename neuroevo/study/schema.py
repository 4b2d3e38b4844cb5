"""The study file: one base experiment under named conditions, over seeds.

A study YAML (strict: unknown keys refused; JSON Schema in
``experiments/studies/schema.json``, ``neuroevo study schema``)::

    name: recruitment            # letters, digits, _ . -
    description: ...
    base: ../hold_load.yaml      # experiment file, relative to this study file
    conditions:                  # {name: {dotted.key: value}}: the keys `--set` takes
      error_only: {fitness.weights.desens: 0.0}
      desens:     {fitness.weights.desens: 0.5}
    seeds: [1, 2, 3, 4, 5, 6, 7, 8]
    reference: error_only        # the condition the others are tested against
    probe: ramp                  # the analyze probe every run's best is measured on
                                 # (null: each run's own task episodes)
    baselines: [size-principle]  # baseline names or genome files (relative to this file)
    permutations: 20             # Dideriksen et al.'s test per run: K random motoneuron
                                 # reassignments of each run's best (0: off, the default)

Each run of the study is the base experiment with the condition's overrides
applied (``neuroevo.config.apply_overrides``, as ``--set`` does) and
``seed`` set to one of ``seeds``.  :func:`load_study` validates every
condition against the experiment schema before anything runs; an error names
the condition (``STUDY.yaml:LINE: conditions.NAME: key: what was expected``)
and is a :class:`neuroevo.errors.UserError` (exit status 2).

Keys a condition may not set: ``seed`` (the study's ``seeds`` decide it),
``output`` (the run folder is ``DIR/runs/<condition>/seed_<s>``), ``backend``
(chosen by ``neuroevo study run``; results do not depend on it) and ``name``.
"""
from __future__ import annotations

import hashlib
import json
import pathlib
from dataclasses import dataclass, field
from typing import Any, Literal, Optional

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from neuroevo.errors import UserError
from neuroevo.study.stats import BOOTSTRAP_SEED

__all__ = ["StudyConfig", "PredictionsConfig", "HypothesisConfig", "ResolvedStudy", "load_study", "parse_study", "study_json_schema",
           "study_hash", "FORBIDDEN_CONDITION_KEYS", "DEFAULT_PROBE", "MAX_PERMUTATIONS"]

DEFAULT_PROBE = "ramp"
#: the most random reassignments a study may ask of each run
MAX_PERMUTATIONS = 10000
#: top-level experiment keys a condition may not override, and why
FORBIDDEN_CONDITION_KEYS = {
    "seed": "set by the study's seeds",
    "output": "the run folder is DIR/runs/<condition>/seed_<s>",
    "backend": "chosen by `neuroevo study run` (results do not depend on it)",
    "name": "the run is named by the study",
}

_NAME = r"^[A-Za-z0-9_.-]+$"


class HypothesisConfig(BaseModel):
    """One registered hypothesis of a ``predictions`` block (``docs/studies.md``)."""
    model_config = ConfigDict(extra="forbid", frozen=True)

    id: str = Field(..., min_length=1, pattern=_NAME,
                    description="unique within the block (letters, digits, _ . -)")
    theory: str = Field(..., min_length=1, description="where the prediction comes from")
    statement: str = Field(..., min_length=1, description="the prediction in words")
    statistic: str = Field(..., min_length=1, description="a per-run column of study.csv "
                           "(validated against the columns the study will produce)")
    test: Literal["wilcoxon", "mannwhitney", "binomial"] = Field(
        ..., description="wilcoxon: one-sample signed-rank of `statistic` in `condition` "
        "against `value`; mannwhitney: `conditions: [A, B]`, A minus B (against a shift of "
        "`value`); binomial: share of runs in `condition` with statistic > value, against p0")
    condition: Optional[str] = Field(None, description="the condition (wilcoxon, binomial)")
    conditions: Optional[list[str]] = Field(None, min_length=2, max_length=2,
                                            description="[A, B] (mannwhitney: A minus B)")
    value: float = Field(0.0, allow_inf_nan=False, description="the null value (wilcoxon), "
                         "the threshold of a run's statistic (binomial), the null shift "
                         "(mannwhitney); default 0")
    p0: Optional[float] = Field(None, gt=0.0, lt=1.0, description="the null share (binomial "
                                "only), in (0, 1)")
    direction: Literal["greater", "less", "two-sided"] = Field(
        ..., description="the predicted direction of the effect")
    sesoi: float = Field(..., ge=0.0, allow_inf_nan=False, description="smallest effect of "
                         "interest, in the statistic's units (binomial: a share)")


class PredictionsConfig(BaseModel):
    """A study's pre-registered predictions (``docs/studies.md``: the verdict rule)."""
    model_config = ConfigDict(extra="forbid", frozen=True)

    seeds: int = Field(..., ge=1, strict=True, description="the number of seeds registered: "
                       "must equal len(seeds) of the study")
    alpha: float = Field(..., gt=0.0, le=0.5, description="the significance level, in (0, 0.5]")
    correction: Literal["holm", "bonferroni", "none"] = Field(
        ..., description="the correction for multiple comparisons, over all hypotheses of "
        "this block")
    hypotheses: list[HypothesisConfig] = Field(..., min_length=1,
                                               description="the registered hypotheses")
    bootstrap_seed: int = Field(BOOTSTRAP_SEED, ge=0, strict=True, description="seed of the "
                                "bootstrap CIs of the estimates (stored in study.json)")


class StudyConfig(BaseModel):
    """One study: a base experiment, named conditions (dotted-key overrides), seeds."""
    model_config = ConfigDict(extra="forbid", frozen=True, title="neuroevo study",
                              json_schema_extra={"$id": "neuroevo-study"})

    name: str = Field("study", min_length=1, pattern=_NAME,
                      description="study name (letters, digits, _ . -)")
    description: str = ""
    base: str = Field(..., min_length=1,
                      description="the base experiment file, relative to the study file")
    conditions: dict[str, dict[str, Any]] = Field(
        ..., min_length=1,
        description="{condition name: {dotted.key: value}}, the keys `neuroevo run --set` "
                    "takes; a condition of {} is the base experiment as it is")
    seeds: list[int] = Field(..., min_length=1, description="master seeds, one run per "
                             "(condition, seed); distinct, >= 0")
    reference: str = Field(..., description="the condition every other is tested against")
    probe: Optional[str] = Field(DEFAULT_PROBE, description="the analyze probe (neuroevo."
                                 "analysis.analyze.PROBES) every run's best genome is measured "
                                 "on; null: measure on each run's own task episodes")
    baselines: list[str] = Field(default_factory=list, description="baseline controller "
                                 "names (e.g. size-principle) or genome files relative to "
                                 "the study file, measured on the same probe")
    permutations: int = Field(0, ge=0, le=MAX_PERMUTATIONS, strict=True,
                              description="Dideriksen et al.'s (2013) functional-advantage "
                              "test of every run's best genome: K random reassignments of its "
                              "motoneurons to the motor units within each muscle (and one in "
                              "size order), re-evaluated on the run's task (neuroevo analyze "
                              "--permutations K); 0: off. A one-sided p below 0.05 needs "
                              "K >= 19")
    predictions: Optional[PredictionsConfig] = Field(
        None, description="pre-registered hypotheses, the test and correction of each, and "
        "alpha (docs/studies.md); `neuroevo study report` gives each a verdict")


def study_json_schema() -> dict:
    """The JSON Schema of a study file (``experiments/studies/schema.json``)."""
    s = StudyConfig.model_json_schema()
    s["properties"]["conditions"]["propertyNames"] = {"pattern": _NAME}
    s["properties"]["seeds"]["items"] = {"type": "integer", "minimum": 0}
    s["properties"]["seeds"]["uniqueItems"] = True
    return s


@dataclass
class ResolvedStudy:
    """A validated study: the file's model, its path and every condition's experiment.

    ``experiments[c]`` is the resolved experiment dict (``neuroevo.config.resolved_dict``)
    of condition ``c`` with the base's seed; :meth:`run_config` gives the
    ``ExperimentConfig`` of one ``(condition, seed)``.  ``baselines``: name ->
    ``{"kind": "name"|"file", "ref": name or absolute path}``."""
    study: StudyConfig
    path: Optional[pathlib.Path]
    base_path: Optional[pathlib.Path]
    experiments: dict[str, dict]
    baselines: dict[str, dict] = field(default_factory=dict)
    #: the base experiment file's own data (before defaults): what the user wrote
    base_data: Optional[dict] = None

    @property
    def conditions(self) -> list[str]:
        return list(self.study.conditions)

    def run_dict(self, condition: str, seed: int, run_dir: Optional[str] = None) -> dict:
        """The resolved experiment dict of one run (seed set, output ``run_dir``)."""
        d = json.loads(json.dumps(self.experiments[condition]))
        d["seed"] = int(seed)
        d["name"] = f"{self.study.name}-{condition}-seed_{int(seed)}"
        d["output"] = run_dir
        return d

    def run_config(self, condition: str, seed: int, run_dir: Optional[str] = None):
        from neuroevo.config import validate_dict
        return validate_dict(self.run_dict(condition, seed, run_dir),
                             f"study {self.study.name}: conditions.{condition}")

    def to_dict(self) -> dict:
        """Plain data of the resolved study (what ``DIR/study.resolved.json`` stores)."""
        return {"study": self.study.model_dump(mode="json"),
                "study_file": str(self.path) if self.path else None,
                "base_file": str(self.base_path) if self.base_path else None,
                "experiments": self.experiments,
                "baselines": self.baselines,
                "base_data": self.base_data}


def study_hash(resolved: "ResolvedStudy | dict") -> str:
    """sha256 of what decides a study's results: every condition's resolved experiment
    (without output, backend, checkpoint, name, description), the seeds, reference,
    probe, baselines (files by content) and, when not 0, permutations."""
    d = resolved.to_dict() if isinstance(resolved, ResolvedStudy) else resolved
    neutral = {"output", "backend", "checkpoint", "name", "description"}
    exps = {c: {k: v for k, v in e.items() if k not in neutral}
            for c, e in d["experiments"].items()}
    st = d["study"]
    payload = {"experiments": exps, "seeds": st["seeds"], "reference": st["reference"],
               "probe": st["probe"],
               "baselines": {n: b.get("sha256", b["ref"]) for n, b in d["baselines"].items()}}
    if st.get("permutations"):              # only when on: a study without it keeps its hash
        payload["permutations"] = int(st["permutations"])
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------
def _line(root, loc) -> Optional[int]:
    """1-based line of the YAML node at ``loc`` (or its deepest existing parent)."""
    node, line = root, (root.start_mark.line + 1 if root is not None else None)
    for key in loc:
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                if isinstance(k, yaml.ScalarNode) and k.value == str(key):
                    line, node = k.start_mark.line + 1, v
                    break
            else:
                return line
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
            line = node.start_mark.line + 1
        else:
            return line
    return line


def _where(source: str, root, loc) -> str:
    line = _line(root, loc)
    return f"{source}:{line}" if line is not None else source


def _dotted(loc) -> str:
    """``a.b.c``; inside ``predictions`` a list index as ``[i]``
    (``predictions.hypotheses[0].statistic``)."""
    if not loc or loc[0] != "predictions":
        return ".".join(str(x) for x in loc)
    out = ""
    for x in loc:
        out += f"[{x}]" if isinstance(x, int) else (f".{x}" if out else str(x))
    return out


def _model_error(exc: ValidationError, source: str, root) -> UserError:
    e = exc.errors(include_url=False)[0]
    loc = [x for x in e["loc"]]
    t = e["type"]
    if loc and loc[0] == "predictions":
        return _predictions_model_error(e, loc, source, root)
    if t == "extra_forbidden":
        keys = ", ".join(sorted(StudyConfig.model_fields)) if len(loc) == 1 else ""
        what = f"unknown key {str(loc[-1])!r}" + (f" (expected one of: {keys})" if keys else "")
    elif t == "missing":
        what = "missing required key"
    elif t in ("int_type", "int_parsing", "int_from_float"):
        what = f"expected an integer, got {e.get('input')!r}"
        if loc and loc[0] == "permutations":
            what = (f"expected an integer from 0 (off) to {MAX_PERMUTATIONS}, "
                    f"got {e.get('input')!r}")
    elif t in ("greater_than_equal", "less_than_equal"):
        lim = (e.get("ctx") or {}).get("ge", (e.get("ctx") or {}).get("le"))
        what = (f"expected an integer {'>=' if t == 'greater_than_equal' else '<='} {lim}, "
                f"got {e.get('input')!r}")
    elif t in ("dict_type",):
        what = f"expected a mapping, got {e.get('input')!r}"
    elif t in ("list_type",):
        what = f"expected a list, got {e.get('input')!r}"
    elif t == "too_short":
        what = "expected at least one entry"
    elif t == "string_pattern_mismatch":
        what = f"expected letters, digits, '_', '.' or '-', got {e.get('input')!r}"
    else:
        what = e.get("msg", t)
    path = ".".join(str(x) for x in loc) or "(top level)"
    return UserError(f"{_where(source, root, loc)}: {path}: {what}")


def _predictions_model_error(e: dict, loc: list, source: str, root) -> UserError:
    t, ctx, got = e["type"], e.get("ctx") or {}, e.get("input")
    if t == "extra_forbidden":
        model = HypothesisConfig if "hypotheses" in loc[:-1] else PredictionsConfig
        what = (f"unknown key {str(loc[-1])!r} (expected one of: "
                f"{', '.join(model.model_fields)})")
    elif t == "missing":
        what = "missing required key"
    elif t == "literal_error":
        what = f"expected one of {ctx.get('expected')}, got {got!r}"
    elif t in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        bounds = {"alpha": "a number in (0, 0.5]", "p0": "a number in (0, 1)",
                  "sesoi": "a number >= 0", "seeds": "an integer >= 1",
                  "bootstrap_seed": "an integer >= 0"}
        what = f"expected {bounds.get(str(loc[-1]), e.get('msg', t))}, got {got!r}"
    elif t in ("int_type", "int_parsing", "int_from_float"):
        what = f"expected an integer, got {got!r}"
    elif t in ("float_type", "float_parsing", "finite_number"):
        what = f"expected a finite number, got {got!r}"
    elif t in ("too_short", "too_long"):
        what = ("expected two conditions [A, B]" if loc[-1] == "conditions"
                else "expected at least one entry")
    elif t == "string_pattern_mismatch":
        what = f"expected letters, digits, '_', '.' or '-', got {got!r}"
    else:
        what = e.get("msg", t)
    return UserError(f"{_where(source, root, loc)}: {_dotted(loc)}: {what}")


def _check_predictions(study: StudyConfig, experiments: dict, source: str, root) -> None:
    """The ``predictions`` block against the study: seeds, unique ids, each test's
    condition(s) and keys, and each statistic against the columns the conditions'
    runs will produce (``neuroevo.study.columns``).  One ``UserError`` line."""
    pr = study.predictions
    if pr is None:
        return
    import difflib
    from neuroevo.study.columns import study_columns

    def fail(loc, what):
        raise UserError(f"{_where(source, root, loc)}: {_dotted(loc)}: {what}")

    if pr.seeds != len(study.seeds):
        fail(["predictions", "seeds"], f"{pr.seeds} registered, but the study lists "
             f"{len(study.seeds)} seeds (seeds: {study.seeds})")
    cols = study_columns(experiments, int(study.permutations))
    known = ", ".join(study.conditions)
    seen: dict[str, int] = {}
    for i, h in enumerate(pr.hypotheses):
        at = ["predictions", "hypotheses", i]
        if h.id in seen:
            fail(at + ["id"], f"{h.id!r} is also the id of hypotheses[{seen[h.id]}] "
                 "(ids must be unique)")
        seen[h.id] = i
        if h.test == "mannwhitney":
            if h.conditions is None:
                fail(at + ["conditions"], "the mannwhitney test needs `conditions: [A, B]` "
                     "(A minus B)")
            if h.condition is not None:
                fail(at + ["condition"], "the mannwhitney test takes `conditions: [A, B]`, "
                     "not `condition`")
            if h.conditions[0] == h.conditions[1]:
                fail(at + ["conditions"], f"expected two different conditions, got "
                     f"{list(h.conditions)}")
            conds = list(h.conditions)
        else:
            if h.condition is None:
                fail(at + ["condition"], f"the {h.test} test needs `condition`")
            if h.conditions is not None:
                fail(at + ["conditions"], f"the {h.test} test takes one `condition`, not "
                     "`conditions`")
            conds = [h.condition]
        if h.test == "binomial" and h.p0 is None:
            fail(at + ["p0"], "the binomial test needs `p0`, the null share in (0, 1)")
        if h.test != "binomial" and h.p0 is not None:
            fail(at + ["p0"], f"p0 is for the binomial test only (this is {h.test})")
        key = "conditions" if h.test == "mannwhitney" else "condition"
        for j, c in enumerate(conds):
            if c not in study.conditions:
                fail(at + [key] + ([j] if key == "conditions" else []),
                     f"{c!r} is not a condition (expected one of: {known})")
        for c in conds:
            if h.statistic not in cols[c]:
                close = difflib.get_close_matches(h.statistic, cols[c], n=4, cutoff=0.6)
                fail(at + ["statistic"], f"{h.statistic!r} is not a per-run column of "
                     f"condition {c} (" + (f"close matches: {', '.join(close)}" if close
                                           else "see `neuroevo study columns`") + ")")


def _check_condition_keys(study: StudyConfig, source: str, root) -> None:
    for name, ov in study.conditions.items():
        import re
        if not re.match(_NAME, name):
            raise UserError(f"{_where(source, root, ['conditions', name])}: conditions.{name}: "
                            "a condition name is a folder name: letters, digits, '_', '.' or '-'")
        for key in ov:
            parts = str(key).split(".")
            if any(not p for p in parts):
                raise UserError(f"{_where(source, root, ['conditions', name, key])}: "
                                f"conditions.{name}: bad key {key!r}")
            if parts[0] in FORBIDDEN_CONDITION_KEYS:
                raise UserError(f"{_where(source, root, ['conditions', name, key])}: "
                                f"conditions.{name}: {key}: a condition may not set "
                                f"{parts[0]!r} ({FORBIDDEN_CONDITION_KEYS[parts[0]]})")


def _baselines(study: StudyConfig, folder: pathlib.Path, source: str, root) -> dict:
    out: dict[str, dict] = {}
    from neuroevo.analysis.baselines import BASELINES
    for i, b in enumerate(study.baselines):
        p = (folder / b)
        if p.suffix in (".json",) or p.is_file():
            if not p.is_file():
                raise UserError(f"{_where(source, root, ['baselines', i])}: baselines.{i}: "
                                f"{b}: no such genome file")
            out[p.stem] = {"kind": "file", "ref": str(p.resolve()),
                           "sha256": hashlib.sha256(p.read_bytes()).hexdigest()}
            continue
        if b not in BASELINES:
            raise UserError(f"{_where(source, root, ['baselines', i])}: baselines.{i}: unknown "
                            f"baseline {b!r} (expected a genome file or one of: "
                            f"{', '.join(sorted(BASELINES))})")
        out[b] = {"kind": "name", "ref": b}
    return out


def _check_probe(study: StudyConfig, source: str, root) -> None:
    """The probe must be known and its task buildable by this version (before any run)."""
    if study.probe is None:
        return
    from neuroevo.analysis.analyze import resolve_probe
    try:
        resolve_probe(study.probe)
    except UserError as exc:
        msg = str(exc).removeprefix("probe: ")
        raise UserError(f"{_where(source, root, ['probe'])}: probe: {msg}") from None


def parse_study(text: str, source: str = "<study>", folder: Optional[pathlib.Path] = None,
                path: Optional[pathlib.Path] = None) -> ResolvedStudy:
    """Parse and validate a study YAML text; ``folder``: where ``base`` is relative to."""
    from neuroevo.config import apply_overrides, parse_experiment, resolved_dict, validate_dict
    folder = pathlib.Path(folder) if folder is not None else pathlib.Path.cwd()
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        line = f":{mark.line + 1}" if mark is not None else ""
        raise UserError(f"{source}{line}: invalid YAML: {problem}") from None
    if not isinstance(data, dict):
        raise UserError(f"{source}:1: (top level): expected a mapping of keys, "
                        f"got {type(data).__name__}")
    seeds = data.get("seeds")
    if isinstance(seeds, list):
        seen = set()
        for i, s in enumerate(seeds):
            if isinstance(s, bool) or not isinstance(s, int):
                raise UserError(f"{_where(source, root, ['seeds', i])}: seeds.{i}: expected an "
                                f"integer >= 0, got {s!r}")
            if s < 0:
                raise UserError(f"{_where(source, root, ['seeds', i])}: seeds.{i}: expected an "
                                f"integer >= 0, got {s}")
            if s in seen:
                raise UserError(f"{_where(source, root, ['seeds', i])}: seeds: seed {s} is "
                                "listed twice")
            seen.add(s)
    try:
        study = StudyConfig.model_validate(data)
    except ValidationError as exc:
        raise _model_error(exc, source, root) from None
    if study.reference not in study.conditions:
        raise UserError(f"{_where(source, root, ['reference'])}: reference: {study.reference!r} "
                        f"is not a condition (expected one of: {', '.join(study.conditions)})")
    _check_condition_keys(study, source, root)
    _check_probe(study, source, root)
    base_path = (folder / study.base)
    try:
        base_text = base_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{_where(source, root, ['base'])}: base: {study.base}: no such "
                        f"experiment file (relative to {folder})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{_where(source, root, ['base'])}: base: {study.base}: cannot read "
                        f"({exc})") from None
    try:
        parse_experiment(base_text, str(base_path))
        base_data = yaml.safe_load(base_text) or {}
    except UserError as exc:
        raise UserError(f"{_where(source, root, ['base'])}: base: the base experiment does not "
                        f"validate: {exc}") from None
    experiments: dict[str, dict] = {}
    for name, ov in study.conditions.items():
        where = _where(source, root, ["conditions", name])
        try:
            d = apply_overrides(base_data, dict(ov))
            cfg = validate_dict(d, str(base_path))
        except UserError as exc:
            raise UserError(f"{where}: conditions.{name}: {exc}") from None
        experiments[name] = resolved_dict(cfg)
    _check_predictions(study, experiments, source, root)
    baselines = _baselines(study, folder, source, root)
    return ResolvedStudy(study, path, base_path.resolve(), experiments, baselines,
                         json.loads(json.dumps(base_data)))


def load_study(path) -> ResolvedStudy:
    """Read and validate a study file (:func:`parse_study`); raises UserError."""
    p = pathlib.Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{path}: no such study file") from None
    except IsADirectoryError:
        raise UserError(f"{path}: is a folder, expected a study YAML file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot read: {exc}") from None
    return parse_study(text, str(path), folder=p.resolve().parent, path=p.resolve())
