"""What every task shares: the episode arrays (:class:`Episodes`), the episode random
stream (:func:`episode_rng`), the task base model (:class:`TaskBase`) and the angle and
load checks of the task models in :mod:`neuroevo.sim.tasks`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from neuroevo.errors import UserError
from neuroevo.sim.loads import flexor_forces, holding_capacity_nm, max_flexor_torque_nm

__all__ = ["TASK_STREAM", "Episodes", "SupportTask", "TaskBase", "episode_rng"]

#: Tag word in the task streams' SeedSequence entropy, keeping them apart from
#: the per-individual streams ``[seed, generation, individual, episode]``.
TASK_STREAM = 0x7A5C_0001

#: Angles a target or a start may take [deg]: strictly inside the range.
_ANGLE_MIN_DEG = 1.0
_ANGLE_MAX_DEG = 179.0

AngleDeg = Annotated[float, Field(ge=_ANGLE_MIN_DEG, le=_ANGLE_MAX_DEG)]
JitterDeg = Annotated[float, Field(ge=0.0, le=90.0)]


def episode_rng(seed: int, generation: int, episode: int) -> np.random.Generator:
    """The generator of one task episode, keyed ``[seed, generation, TASK_STREAM, episode]``."""
    ss = np.random.SeedSequence([int(seed), int(generation), TASK_STREAM, int(episode)])
    return np.random.default_rng(ss)


@dataclass(frozen=True)
class Episodes:
    """The episodes of one generation, shared by every individual.

    Fields:
        theta0: ``(n_ep,)`` start angle [rad].
        omega0: ``(n_ep,)`` start angular velocity [rad/s].
        target: ``(n_ep, n_steps)`` target angle per plant step [rad].
        ext_torque: ``(n_ep, n_steps)`` external torque per step [N m, counterclockwise].
        dt: plant step [s].
        settle_steps: first step counted in the angle-error RMS.
        plant_overrides: ``PlantParams`` keys this task overrides (see
            :meth:`TaskBase.plant_overrides`); empty for most tasks.
        force_ref: ``(n_ep, n_steps)`` muscle-1 force reference per step [N] of a force task
            (``levels``; 0 where a step is not scored), or None (the angle tasks): the
            kernels then score the relative force error instead of the angle error
            (:mod:`neuroevo.sim.closed_loop`, ``error_rms``).
        force_norm: ``(n_ep, n_steps)`` the relative force error's normaliser per step [N]
            (the cyclic ``levels`` task's mean level force, where its ``force_ref`` is the
            instantaneous target), or None: the normaliser is ``force_ref`` itself.
    """

    theta0: np.ndarray
    omega0: np.ndarray
    target: np.ndarray
    ext_torque: np.ndarray
    dt: float
    settle_steps: int
    plant_overrides: dict = field(default_factory=dict)
    force_ref: np.ndarray | None = None
    force_norm: np.ndarray | None = None

    @property
    def n_episodes(self) -> int:
        return int(self.theta0.shape[0])

    @property
    def n_steps(self) -> int:
        return int(self.target.shape[1])


class TaskBase(BaseModel):
    """Options every task has."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    episodes: int = Field(2, ge=1, le=100_000, description="episodes per individual per generation")
    duration_s: float = Field(5.0, gt=0.0, le=3600.0, description="episode length [s]")
    settle_s: float = Field(1.0, ge=0.0, description="start of the error-RMS window [s]")
    resample_each_generation: bool = Field(
        False, description="fresh episodes every generation (true) or the same ones (false)")
    encoder_noise_sigma: float = Field(
        0.0, ge=0.0, le=10.0,
        description="relative s.d. of the noise on every encoder's rate (0: deterministic "
                    "encoders); streams keyed by (seed, generation, individual, episode)")

    @model_validator(mode="after")
    def _settle_inside(self):
        if self.settle_s >= self.duration_s:
            raise ValueError(f"settle_s ({self.settle_s}) must be less than duration_s ({self.duration_s})")
        return self

    # ---- generation ------------------------------------------------------------
    def n_steps(self, dt: float) -> int:
        """Plant steps per episode at step ``dt`` [s]."""
        return max(1, int(round(self.duration_s / dt)))

    def settle_steps(self, dt: float) -> int:
        """Index of the first step inside the error-RMS window."""
        return min(int(round(self.settle_s / dt)), self.n_steps(dt) - 1)

    def plant_overrides(self) -> dict[str, Any]:
        """Overrides of the plant for this task (semantic keys).

        Keys are ``plant.PlantParams`` keys, applied as
        ``PlantParams.from_dict({**params.to_dict(), **overrides})``; withdraw sets
        ``obstacle_enabled``, ``obstacle_angle_rad`` and ``obstacle_dir`` (+1: the
        obstacle occupies theta > angle, -1: theta < angle).
        """
        return {}

    def needs_plant(self) -> bool:
        """True when the episodes depend on the plant (a load given as a fraction of its strength)."""
        return False

    def check_plant(self, plant_params) -> None:
        """Raise :class:`UserError` (one line) if this task cannot run on ``plant_params``
        (e.g. a load beyond what the limb can hold).  Called by :meth:`make_episodes` when it
        is given the plant, and by the config loader."""

    def _external_load(self, t, target_rad: float, plant_params):
        """The task's load ``(n_steps,)`` [N m] at step starts ``t`` [s] for an episode whose
        target is ``target_rad``, or None (no load).  ``plant_params`` may be None unless
        :meth:`needs_plant`."""
        return None

    def make_episodes(self, seed: int, generation: int, dt: float, plant=None) -> Episodes:
        """The episodes of ``generation`` for plant step ``dt`` [s], deterministic in (seed, generation).

        ``plant``: the ``plant.PlantParams`` the episodes run on (overrides applied); needed by
        tasks whose load is a fraction of the limb's strength (:meth:`needs_plant`), and used to
        refuse a load the limb cannot hold (:meth:`check_plant`).
        """
        if not (dt > 0.0 and math.isfinite(dt)):
            raise UserError(f"task: plant step dt must be positive and finite, got {dt!r}")
        if plant is None and self.needs_plant():
            raise UserError(f"task {self.name}: its load is a fraction of the limb's strength, "
                            f"so its episodes need the plant (make_episodes(..., plant=...))")
        if plant is not None:
            self.check_plant(plant)
        n_ep, n_steps = self.episodes, self.n_steps(dt)
        g = int(generation) if self.resample_each_generation else 0
        theta0 = np.empty(n_ep)
        omega0 = np.zeros(n_ep)
        target = np.empty((n_ep, n_steps))
        ext = np.zeros((n_ep, n_steps))
        t = np.arange(n_steps) * dt
        for ep in range(n_ep):
            rng = episode_rng(seed, g, ep)
            theta0[ep], omega0[ep] = self._episode(rng, t, target[ep], ext[ep])
            load = self._external_load(t, float(target[ep, 0]), plant)
            if load is not None:
                ext[ep] += load
        for name, arr in (("theta0", theta0), ("omega0", omega0), ("target", target), ("ext_torque", ext)):
            if not np.all(np.isfinite(arr)):  # pragma: no cover - validated models cannot produce this
                raise UserError(f"task {self.name}: generated non-finite {name}")
        return Episodes(theta0=theta0, omega0=omega0, target=target, ext_torque=ext, dt=float(dt),
                        settle_steps=self.settle_steps(dt), plant_overrides=self.plant_overrides())

    def _episode(self, rng, t, target_out, ext_out):  # pragma: no cover - abstract
        raise NotImplementedError


class SupportTask(TaskBase):
    """An isometric force task on the support at ``angle_deg`` (``levels``, ``force_ramp``).

    The plant's obstacle is the support: enabled at ``angle_deg`` on the extension
    side, so muscle 1 presses the limb down onto it.  A subclass declares the field
    ``angle_deg`` [deg] itself (the fields' order is the config's, and its hash).
    """

    @property
    def angle_rad(self) -> float:
        """The support angle [rad]."""
        return math.radians(self.angle_deg)

    def plant_overrides(self) -> dict[str, Any]:
        return {"obstacle_enabled": True, "obstacle_angle_rad": self.angle_rad, "obstacle_dir": 1}

    def needs_plant(self) -> bool:
        return True

    def f1_max_n(self, plant_params) -> float:
        """``F1_max`` [N]: muscle 1's maximal force at the support angle (every unit
        tetanised at nominal C0)."""
        return float(flexor_forces(plant_params, self.angle_rad)[0])


def _jit(rng: np.random.Generator, jitter_deg: float) -> float:
    """A uniform draw in [-jitter, jitter] [rad]; draws even when jitter is 0 (stream layout fixed)."""
    u = rng.uniform(-1.0, 1.0)
    return math.radians(jitter_deg) * u


def _clip_angle(x: float) -> float:
    return min(max(x, math.radians(_ANGLE_MIN_DEG)), math.radians(_ANGLE_MAX_DEG))


def _check_load(task, plant_params, targets_rad, peak_nm_of, key: str) -> None:
    """UserError when the load ``peak_nm_of(target)`` [N m] exceeds the holding capacity there."""

    for tg in targets_rad:
        need = peak_nm_of(tg)
        cap = holding_capacity_nm(plant_params, tg)
        if need > cap:
            tmax = max_flexor_torque_nm(plant_params, tg)
            raise UserError(
                f"task.{key}: a load of {need:.4g} N m at {math.degrees(tg):.1f} deg is beyond what "
                f"the limb can hold there ({cap:.4g} N m = {cap / tmax:.3f} of muscle 1's maximal "
                f"torque {tmax:.4g} N m, the rest going to the weight and passive torques)")


def _targets_of(task) -> list[float]:
    """The extreme targets [rad] a task's episodes can have (target_deg +- target_jitter_deg)."""
    lo = _clip_angle(math.radians(task.target_deg - task.target_jitter_deg))
    hi = _clip_angle(math.radians(task.target_deg + task.target_jitter_deg))
    mid = _clip_angle(math.radians(task.target_deg))
    return sorted({lo, mid, hi})
