"""The evaluation a backend runs, as plain data, and the helpers every backend shares.

What a backend needs to know about the evaluation is an :class:`EvalSpec`:
plain data (encoding name and parameters, task dict, plant parameter dict,
seed) that is cheap to ship to a worker.  Workers rebuild the encoding, task
and plant parameters from it once and keep them in :data:`_BUILD_CACHE`, keyed
by :meth:`EvalSpec.digest`.

An *evaluator* is the function a backend calls on a batch::

    evaluator(spec, genes, generation, index_offset, threads) -> Metrics

with ``genes`` ``(n_batch, n_genes)`` float64 and the returned metrics a
named-arrays object of arrays ``(n_batch, n_episodes)`` with ``.as_dict()``.
The default, :func:`default_evaluator`, calls :func:`neuroevo.sim.evaluate`; tests
(and future kernels) may pass another one.  It must be a module-level function
so that it can be sent to workers by reference.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from neuroevo.errors import UserError

__all__ = [
    "EvalSpec",
    "Evaluator",
    "default_evaluator",
    "build_spec",
    "spec_from_config",
    "built_objects",
    "batch_ranges",
    "auto_batch_count",
    "concat_metrics",
    "metrics_to_dict",
    "metrics_from_dict",
    "check_genes",
]

#: ``evaluator(spec, genes (n, n_genes) float64, generation, index_offset, threads) -> Metrics``
Evaluator = Callable[["EvalSpec", np.ndarray, int, int, "int | None"], Any]


def _canonical_json(obj: Any) -> str:
    """JSON text with sorted keys and no spaces: equal data -> equal text."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _plain(obj: Any, where: str) -> Any:
    """``obj`` as plain JSON data (dict/list/str/int/float/bool/None).

    Raises :class:`UserError` naming ``where`` if it cannot be represented
    (e.g. a NaN or an object that is not data).
    """
    try:
        return json.loads(_canonical_json(obj))
    except (TypeError, ValueError) as exc:
        raise UserError(f"{where}: not plain JSON data ({exc})") from None


@dataclass(frozen=True, eq=True)
class EvalSpec:
    """Plain-data description of an evaluation, cheap to send to workers.

    Attributes:
        encoding: registered encoding name (``genomes.make_encoding``).
        encoding_params: keyword parameters of the encoding (JSON data).
        task: the task as a dict (``neuroevo.sim.tasks.make_task`` input).
        plant: flat plant parameter dict (``plant.PlantParams.from_dict`` input).
        seed: experiment seed (int >= 0).
    """

    encoding: str
    encoding_params: Mapping[str, Any] = field(default_factory=dict)
    task: Mapping[str, Any] = field(default_factory=dict)
    plant: Mapping[str, Any] = field(default_factory=dict)
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.encoding, str) or not self.encoding:
            raise UserError(f"evaluation spec: encoding must be a non-empty name, got {self.encoding!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise UserError(f"evaluation spec: seed must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "encoding_params", _plain(dict(self.encoding_params), "evaluation spec: encoding_params"))
        object.__setattr__(self, "task", _plain(dict(self.task), "evaluation spec: task"))
        object.__setattr__(self, "plant", _plain(dict(self.plant), "evaluation spec: plant"))

    def to_dict(self) -> dict[str, Any]:
        """The spec as plain JSON data (exact inverse of :meth:`from_dict`)."""
        return {
            "encoding": self.encoding,
            "encoding_params": dict(self.encoding_params),
            "task": dict(self.task),
            "plant": dict(self.plant),
            "seed": self.seed,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "EvalSpec":
        """Rebuild a spec from :meth:`to_dict` output; unknown keys are refused."""
        known = {"encoding", "encoding_params", "task", "plant", "seed"}
        extra = sorted(set(d) - known)
        if extra:
            raise UserError(f"evaluation spec: unknown key {extra[0]!r} (expected one of {sorted(known)})")
        if "encoding" not in d:
            raise UserError("evaluation spec: missing key 'encoding'")
        return cls(**dict(d))

    def digest(self) -> str:
        """SHA-256 (hex) of the canonical JSON of the spec: the worker cache key."""
        return hashlib.sha256(_canonical_json(self.to_dict()).encode()).hexdigest()


def build_spec(encoding: Any, task: Any, plant_params: Any, seed: int) -> EvalSpec:
    """An :class:`EvalSpec` from live objects.

    Args:
        encoding: an encoding from ``genomes.make_encoding`` (has ``name`` and
            ``params``, or ``to_dict()`` returning ``{"name":..., "params":...}``).
        task: a task model (pydantic; ``model_dump(mode="json")``) or a dict.
        plant_params: a ``plant.PlantParams`` (``to_dict()``) or a dict.
        seed: experiment seed.
    """
    if hasattr(encoding, "to_dict"):
        ed = dict(encoding.to_dict())
        name = ed.pop("name", getattr(encoding, "name", None))
        params = ed.pop("params", ed)
    else:
        name = getattr(encoding, "name")
        params = dict(getattr(encoding, "params", {}))
    if hasattr(task, "model_dump"):
        task_d = task.model_dump(mode="json")
    else:
        task_d = dict(task)
    plant_d = plant_params.to_dict() if hasattr(plant_params, "to_dict") else dict(plant_params)
    return EvalSpec(encoding=name, encoding_params=params, task=task_d, plant=plant_d, seed=int(seed))


def spec_from_config(cfg: Any) -> EvalSpec:
    """The :class:`EvalSpec` of an ``neuroevo.config.ExperimentConfig``.

    Uses the config's encoding name and parameters, its task (dumped as JSON
    data), its plant overrides (``PlantParams.from_dict`` fills the defaults)
    and its seed; nothing else of the config affects an evaluation.
    """
    task = cfg.task.model_dump(mode="json") if hasattr(cfg.task, "model_dump") else dict(cfg.task)
    return EvalSpec(encoding=cfg.encoding.name, encoding_params=dict(cfg.encoding.params),
                    task=task, plant=dict(cfg.plant), seed=int(cfg.seed))


# --------------------------------------------------------------------------------
# Rebuilding the objects of a spec (once per process) and the default evaluator
# --------------------------------------------------------------------------------

#: digest -> (encoding, task, plant_params); filled once per process (worker).
_BUILD_CACHE: dict[str, tuple[Any, Any, Any]] = {}


def built_objects(spec: EvalSpec) -> tuple[Any, Any, Any]:
    """``(encoding, task, plant_params)`` of ``spec``, built once per process."""
    key = spec.digest()
    hit = _BUILD_CACHE.get(key)
    if hit is None:
        from genomes import make_encoding
        from neuroevo.sim.tasks import make_task
        from plant import PlantParams

        try:
            plant_params = PlantParams.from_dict(dict(spec.plant))
        except (ValueError, TypeError, KeyError) as exc:  # PlantParamsError is a ValueError
            raise UserError(f"evaluation spec: plant: {str(exc).splitlines()[0] if str(exc) else exc!r}") from None
        hit = (
            make_encoding(spec.encoding, **dict(spec.encoding_params)),  # UserError on bad input
            make_task(dict(spec.task)),  # UserError on bad input
            plant_params,
        )
        _BUILD_CACHE[key] = hit
    return hit


def default_evaluator(spec: EvalSpec, genes: np.ndarray, generation: int, index_offset: int, threads: int | None):
    """Evaluate ``genes`` (rows ``index_offset ...``) with :func:`neuroevo.sim.evaluate`."""
    from neuroevo.sim.evaluate import evaluate

    encoding, task, plant_params = built_objects(spec)
    return evaluate(genes, encoding, task, plant_params, spec.seed, generation,
                    index_offset=index_offset, threads=threads)


# --------------------------------------------------------------------------------
# Batches and metrics
# --------------------------------------------------------------------------------

def check_genes(genes: Any) -> np.ndarray:
    """``genes`` as a C-contiguous ``(n_pop, n_genes)`` float64 array (n_pop >= 1)."""
    g = np.ascontiguousarray(genes, dtype=np.float64)
    if g.ndim != 2 or g.shape[0] < 1:
        raise ValueError(f"genes must have shape (n_pop >= 1, n_genes), got {g.shape}")
    return g


def auto_batch_count(n_pop: int, n_workers: int, per_worker: int = 4) -> int:
    """Number of batches for ``n_pop`` individuals on ``n_workers`` workers.

    ``per_worker`` batches per worker (default 4: enough for the scheduler to
    balance batches of unequal cost (diverged episodes end early) and a slow or
    lost worker, few enough that the per-task overhead, a few ms, stays
    negligible), never more batches than individuals.
    """
    return max(1, min(int(n_pop), int(n_workers) * int(per_worker)))


def batch_ranges(n_pop: int, *, n_batches: int | None = None, batch_size: int | None = None) -> list[tuple[int, int]]:
    """Contiguous ``[(i, j), ...]`` covering ``0:n_pop`` in order.

    Exactly one of ``n_batches`` (sizes differ by at most one) or
    ``batch_size`` (all batches that size, the last one smaller) is given.
    """
    if n_pop < 1:
        raise ValueError(f"n_pop must be >= 1, got {n_pop}")
    if (n_batches is None) == (batch_size is None):
        raise ValueError("give exactly one of n_batches or batch_size")
    if batch_size is not None:
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        return [(i, min(i + batch_size, n_pop)) for i in range(0, n_pop, batch_size)]
    k = max(1, min(int(n_batches), n_pop))
    base, rem = divmod(n_pop, k)
    out, i = [], 0
    for b in range(k):
        j = i + base + (1 if b < rem else 0)
        out.append((i, j))
        i = j
    return out


def metrics_to_dict(m: Any) -> dict[str, np.ndarray]:
    """The named arrays of a metrics object (``.as_dict()``, or a dict itself)."""
    d = m.as_dict() if hasattr(m, "as_dict") else m
    if not isinstance(d, Mapping):
        raise TypeError(f"metrics must have .as_dict() or be a mapping, got {type(m).__name__}")
    return {k: np.asarray(v) for k, v in d.items()}


def concat_metrics(parts: Sequence[Mapping[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Concatenate per-batch metric dicts along the population axis, in order."""
    if not parts:
        raise ValueError("no metric batches to concatenate")
    keys = list(parts[0].keys())
    for p in parts[1:]:
        if list(p.keys()) != keys:
            raise ValueError(f"metric batches disagree on names: {keys} vs {list(p.keys())}")
    return {k: np.concatenate([np.asarray(p[k]) for p in parts], axis=0) for k in keys}


def metrics_from_dict(cls: type, d: Mapping[str, np.ndarray]) -> Any:
    """An instance of the metrics class ``cls`` from its ``as_dict()`` arrays."""
    if cls is dict:
        return dict(d)
    if hasattr(cls, "from_dict"):
        return cls.from_dict(dict(d))
    return cls(**d)
