"""Loading an experiment: YAML text -> validated :class:`ExperimentConfig`, with overrides.

Only ``yaml.compose`` / ``yaml.safe_load`` are used.  Every error is one line
``FILE:LINE: key.path: what was expected`` raised as :class:`neuroevo.errors.UserError`
(see :mod:`neuroevo.config.yaml_errors`).

Beyond the schema, :func:`validate_dict` checks what needs the other packages:
the plant overrides build a ``plant.PlantParams``, the encoding builds with
``genomes.make_encoding``, the encoding's motoneurons match the plant's
motor units, and the task can run on the plant (a task load the limb can hold).
"""
from __future__ import annotations

import json
import pathlib
import re
from typing import Any, Optional

import yaml
from pydantic import ValidationError

import genomes
from neuroevo.errors import UserError
from neuroevo.config.encoding import encoding_params_dict
from neuroevo.config.experiment import ExperimentConfig, resolved_dict
from neuroevo.config.yaml_errors import describe, format_error, where
from plant import PlantParams, PlantParamsError

__all__ = ["validate_dict", "parse_experiment", "load_experiment", "apply_overrides",
           "resolve_plant", "resolve_encoding"]


def validate_dict(data: Any, source: str = "<config>", root=None) -> ExperimentConfig:
    """Validate plain data (already loaded) into an ExperimentConfig, or raise UserError.

    ``root``: the composed YAML node tree of ``data`` (None: messages without line numbers).
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserError(f"{source}:1: (top level): expected a mapping of keys, "
                        f"got {type(data).__name__}")
    try:
        cfg = ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        errs = exc.errors(include_url=False)
        msg = format_error(errs[0], data, root, source)
        if len(errs) > 1:
            msg += f" (and {len(errs) - 1} more error{'s' if len(errs) > 2 else ''})"
        raise UserError(msg) from None
    plant_params = _check_plant(cfg, source, root)
    cfg = _follow_plant_units(cfg, data, plant_params)
    _check_encoding(cfg, source, root, plant_params)
    _check_task_plant(cfg, source, root, plant_params)
    return cfg


def _follow_plant_units(cfg: ExperimentConfig, data: dict, plant_params: PlantParams
                        ) -> ExperimentConfig:
    """An encoding whose ``n_mu`` the file leaves unset gets the plant's motor units.

    So ``--set plant.pool=graded`` alone gives a network with one motoneuron per unit
    of the graded pool.  A config whose plant has the default 16 units, or that sets
    ``encoding.params.n_mu`` itself, is returned unchanged (same ``config_hash``); a
    set ``n_mu`` that differs from the plant is refused by :func:`_check_n_mu`.
    """
    params = cfg.encoding.params
    fields = type(params).model_fields
    if "n_mu" not in fields:
        return cfg
    fill: dict = {}
    if "n_mu" not in params.model_fields_set and int(params.n_mu) != int(plant_params.n_mu):
        fill["n_mu"] = int(plant_params.n_mu)
    if fill or int(params.n_mu) == int(plant_params.n_mu):
        # an encoding that knows its units' sizes and muscles (common_drive) follows a
        # non-default plant's units when the file leaves them unset
        c0 = [float(x) for x in plant_params.mu_c0_gf]
        mus = [int(m) + 1 for m in plant_params.mu_muscle]
        default = PlantParams()
        is_default = (len(c0) == len(default.mu_c0_gf)
                      and c0 == [float(x) for x in default.mu_c0_gf]
                      and mus == [int(m) + 1 for m in default.mu_muscle])
        if not is_default:
            if "unit_sizes" in fields and "unit_sizes" not in params.model_fields_set:
                fill["unit_sizes"] = c0
            if "unit_muscle" in fields and "unit_muscle" not in params.model_fields_set:
                fill["unit_muscle"] = mus
    if not fill:
        return cfg
    enc = dict(data.get("encoding") or {})
    enc["params"] = {**dict(enc.get("params") or {}), **fill}
    return ExperimentConfig.model_validate({**data, "encoding": enc})


def _compose(text: str, source: str):
    """``(root node tree, plain data)`` of YAML text, or UserError naming the bad line."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        line = f":{mark.line + 1}" if mark is not None else ""
        raise UserError(f"{source}{line}: invalid YAML: {problem}") from None
    return root, data


def _refuse_empty(data: Any, source: str) -> None:
    """An empty or comment-only file is refused: it would silently run every default."""
    if data is None:
        raise UserError(f"{source}: empty experiment file (no keys, only comments or blank "
                        f"lines); give at least a name, e.g. `name: my-run`")


def parse_experiment(text: str, source: str = "<config>") -> ExperimentConfig:
    """Parse YAML text (safe loader only) and validate it; empty text is refused."""
    root, data = _compose(text, source)
    _refuse_empty(data, source)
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
    root, data = _compose(text, str(path))
    _refuse_empty(data, str(path))
    if overrides:
        data = apply_overrides(data, overrides)
    cfg = validate_dict(data, str(path), root)
    _check_initial_genomes(cfg, str(path), root)
    return cfg


def _check_initial_genomes(cfg: ExperimentConfig, source: str, root) -> None:
    """``initial_genomes`` must be a readable genome or population file of the experiment's
    encoding (checked when an experiment file is loaded, i.e. by run and validate; not
    when a run folder is resumed, which does not read it again)."""
    if not cfg.initial_genomes:
        return
    from genomes import io as gio

    loc = ["initial_genomes"]
    at = where(source, root, loc)
    path = cfg.initial_genomes
    try:
        try:
            rec = gio.load_genome(path)
        except gio.GenomeFileError as exc:
            if "holds kind 'population'" not in str(exc):
                raise
            rec = gio.load_population(path)
    except UserError as exc:
        msg = " ".join(str(exc).split())
        raise UserError(f"{at}: initial_genomes: {msg}") from None
    enc = resolve_encoding(cfg)
    if rec.encoding != enc:
        raise UserError(f"{at}: initial_genomes: {path}: genomes of encoding {rec.encoding!r}, "
                        f"but the experiment uses {enc!r}")


def apply_overrides(data: dict, overrides: dict) -> dict:
    """Return a copy of ``data`` with dotted-key overrides set (``{"task.n_episodes": 1}``).

    A section the data leaves out starts from its embedded defaults, so
    ``algorithm.sigma`` on a file without ``algorithm:`` keeps ``name: ga``.
    """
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
# cross-package checks: plant overrides, encoding, motor units
# ---------------------------------------------------------------------------
def resolve_plant(cfg: ExperimentConfig) -> PlantParams:
    """``plant.PlantParams`` of the config (defaults + overrides). Raises UserError."""
    return _check_plant(cfg, "<config>", None)


def _check_plant(cfg: ExperimentConfig, source: str, root) -> PlantParams:
    try:
        return PlantParams.from_dict(dict(cfg.plant))
    except PlantParamsError as exc:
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
        raise UserError(f"{where(source, root, loc)}: {'.'.join(loc)}: {msg}") from None


def resolve_encoding(cfg: ExperimentConfig, plant_params: Optional[PlantParams] = None):
    """The encoding object of the config (``genomes.make_encoding``). Raises UserError.

    ``plant_params``: the plant it must match (None: :func:`resolve_plant` of ``cfg``).
    """
    if plant_params is None:
        plant_params = resolve_plant(cfg)
    return _check_encoding(cfg, "<config>", None, plant_params)


def _check_encoding(cfg: ExperimentConfig, source: str, root, plant_params: PlantParams):
    name = cfg.encoding.name
    if name not in genomes.ENCODINGS:
        raise UserError(f"{where(source, root, ['encoding', 'name'])}: encoding.name: "
                        f"unknown encoding {name!r} "
                        f"(expected one of: {', '.join(sorted(genomes.ENCODINGS))})")
    try:
        enc = genomes.make_encoding(name, **encoding_params_dict(cfg))
    except UserError as exc:
        msg = str(exc).strip().splitlines()[0]
        msg = re.sub(r"^encoding '[^']*':\s*", "", msg)
        m = re.match(r"^([A-Za-z_]\w*(?:\.\w+)*): (.*)$", msg)
        loc = ["encoding", "params"] + (m.group(1).split(".") if m else [])
        msg = m.group(2) if m else msg
        raise UserError(f"{where(source, root, loc)}: {'.'.join(loc)}: {msg}") from None
    except ValidationError as exc:
        e = exc.errors(include_url=False)[0]
        loc = ["encoding", "params"] + [str(x) for x in e["loc"]]
        raise UserError(f"{where(source, root, loc)}: {'.'.join(loc)}: {describe(e)}") from None
    except (ValueError, TypeError, KeyError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        loc = ["encoding", "params"]
        raise UserError(f"{where(source, root, loc)}: {'.'.join(loc)}: {msg}") from None
    _check_n_mu(enc, plant_params, source, root)
    _check_units(enc, plant_params, source, root)
    return enc


def _check_units(enc, plant_params: PlantParams, source: str, root) -> None:
    """An encoding that knows its motor units (``check_plant``, e.g. common_drive's sizes and
    muscles) must agree with the plant's."""
    check = getattr(enc, "check_plant", None)
    if not callable(check):
        return
    try:
        check(plant_params)
    except UserError as exc:
        msg = str(exc).strip().splitlines()[0]
        m = re.match(r"^encoding\.params\.(\w+): (.*)$", msg)
        loc = ["encoding", "params"] + ([m.group(1)] if m else [])
        msg = m.group(2) if m else msg
        raise UserError(f"{where(source, root, loc, fallback_loc=['encoding'])}: "
                        f"{'.'.join(loc)}: {msg}") from None


def _check_task_plant(cfg: ExperimentConfig, source: str, root, plant_params: PlantParams) -> None:
    """The task must be able to run on the plant (e.g. a load the limb can hold)."""
    from neuroevo.sim.evaluate import task_plant

    try:
        cfg.task.check_plant(task_plant(cfg.task, plant_params))
    except UserError as exc:
        msg = str(exc).strip().splitlines()[0]
        m = re.match(r"^task\.([A-Za-z_]\w*): (.*)$", msg)
        loc = ["task", m.group(1)] if m else ["task"]
        msg = m.group(2) if m else msg
        raise UserError(f"{where(source, root, loc, fallback_loc=['task'])}: "
                        f"{'.'.join(loc)}: {msg}") from None


def _check_n_mu(enc, plant_params: PlantParams, source: str, root) -> None:
    """The encoding's motoneurons must match the plant's motor units (one per unit).

    An encoding whose parameters have no ``n_mu`` has no such constraint.
    """
    n_enc = getattr(enc.params, "n_mu", None)
    if n_enc is not None and int(n_enc) != int(plant_params.n_mu):
        loc = ["encoding", "params", "n_mu"]
        raise UserError(f"{where(source, root, loc, fallback_loc=['encoding'])}: "
                        f"encoding.params.n_mu: must equal the plant's motor units "
                        f"({plant_params.n_mu}, from its mix), got {n_enc}")
