"""Tasks: what a controller is asked to do, as data, and its episodes.

A task is a frozen pydantic model (unknown keys refused) that the experiment
YAML embeds under ``task:``; the ``name`` key selects the kind (a discriminated
union, :data:`TaskConfig`).  Angles in the YAML are degrees (keys end in
``_deg``), times seconds (``_s``), torques N m (``_nm``); everything a task
generates is SI (rad, rad/s, N m).

Every task turns ``(seed, generation, episode index)`` into its episodes through
``numpy.random.SeedSequence`` (:func:`episode_rng`), so every individual of a
generation meets the same episodes, whatever the batch split or thread count.
With ``resample_each_generation: false`` (the default) the generation is not
part of the key: the same episodes every generation.

Kinds (theta = 0 is fully flexed, pi hangs straight down; gravity pulls toward
pi; muscle 1 flexes toward 0, muscle 2 extends toward pi):

- ``hold``: hold ``target_deg`` against gravity from ``theta0_deg``; optionally
  against a constant external load (``load_nm``, or ``load_fraction`` of muscle
  1's maximal isometric torque at the target angle).
- ``ramp``: hold ``target_deg`` while an external load rises slowly from 0 to
  ``peak_fraction`` of that maximal torque and falls back (a triangle, or a
  trapezoid with ``plateau_s``): the protocol recruitment thresholds are
  measured with.
- ``reach``: the target steps between ``targets_deg`` every ``segment_s``.
- ``track``: a smooth target, ``center_deg`` plus a sum of sinusoids whose
  phases are drawn per episode.
- ``perturb``: hold ``target_deg`` while external torque pulses (square, of
  ``pulse_amplitude_nm`` for ``pulse_duration_s``) push the limb.
- ``withdraw``: the plant's obstacle is switched on at ``obstacle_deg``; the
  target lies ``beyond_deg`` past it, so the limb moves toward it; on contact
  (cutaneous input) the controller should move away.  Scored by the kernel's
  ``contact`` (time in contact) and ``withdrawal`` (distance from the obstacle
  after first contact) metrics.
- ``levels``: hold force levels (fractions of muscle 1's maximal isometric
  force, default 2, 5, 10, 20 %, 4 s each, in an order drawn per episode)
  with the limb resting on a support (isometric); scored on the force error
  relative to each level (:class:`LevelsTask`); with ``cycle_hz`` > 0 the target
  cycles around each level (``1 + cycle_amplitude sin(2 pi cycle_hz t)``, phase 0
  at each level's start), the error still relative to the level's mean.

Every kind has ``episodes``, ``duration_s``, ``settle_s`` (the angle-error RMS
is taken over steps at or after ``settle_s``), ``resample_each_generation`` and
``encoder_noise_sigma`` (seeded noise on the encoders' rates, 0 by default;
keyed by seed, generation, global individual index and episode, so it is the
same whatever the batch split); most have ``*_jitter_deg`` keys: a uniform draw in ``[-jitter, +jitter]`` added
per episode.

Loads (``hold``'s ``load_nm``/``load_fraction``, ``ramp``): a load is a
positive (counterclockwise) external torque, which pulls the limb down toward
pi like gravity, so muscle 1 (the flexor) must hold it.  Fractions are of
``T_max(target)``, muscle 1's isometric torque with every unit tetanised at
nominal C0 (:mod:`neuroevo.sim.loads`); a load the limb cannot hold even then
(above the holding capacity ``C(target)`` = ``T_max`` minus the weight and the
passive torques) is refused with a one-line error.  These tasks need the plant:
``make_episodes(seed, generation, dt, plant=params)`` (``neuroevo.evaluate``
passes it).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Optional, Union

import numpy as np
from pydantic import Field, TypeAdapter, ValidationError, model_validator

from plant import libm
from neuroevo.errors import UserError
from neuroevo.sim.task_base import (  # re-exported: the shared part of every task
    TASK_STREAM, _ANGLE_MAX_DEG, _ANGLE_MIN_DEG, AngleDeg, Episodes, JitterDeg, TaskBase,
    _check_load, _clip_angle, _jit, _targets_of, episode_rng,
)
from neuroevo.sim.force_ramp import ForceRampTask
from neuroevo.sim.levels_task import CYCLE_AMPLITUDE_DEFAULT, CYCLE_HZ_MAX, LevelsTask  # noqa: F401 (re-exported)

__all__ = [
    "TASK_STREAM",
    "Episodes",
    "HoldTask",
    "ReachTask",
    "TrackTask",
    "PerturbTask",
    "WithdrawTask",
    "ForceRampTask",
    "RampTask",
    "LevelsTask",
    "TaskConfig",
    "TASKS",
    "make_task",
    "episode_rng",
]

class HoldTask(TaskBase):
    """Hold ``target_deg`` against gravity from ``theta0_deg`` (both jittered per episode).

    Optional constant load, from step 0 to the end (at most one of the two keys),
    reached after a linear rise over ``load_rise_s`` (default 0: a step at t = 0;
    a rise gives the muscle time to build force before the limb falls, since a
    constant torque, unlike the weight, does not fade as the limb hangs down; a
    rise longer than the episode is cut off at its end):

    - ``load_nm`` [N m] >= 0: an external torque pulling the limb down (toward pi);
    - ``load_fraction`` in [0, 1]: that load as a fraction of ``T_max(target)``,
      muscle 1's maximal isometric torque at the episode's target
      (:func:`neuroevo.sim.loads.max_flexor_torque_nm`; 0.1564 N m at 90 deg
      with the default plant, whose weight is 0.26 of it there).

    A load beyond the holding capacity at a target the episodes can have
    (``target_deg +- target_jitter_deg``) is refused (one-line error, exit 2).
    With neither key (the default) the episodes are bit for bit today's.
    """

    name: Literal["hold"] = "hold"
    target_deg: AngleDeg = 90.0
    target_jitter_deg: JitterDeg = 0.0
    theta0_deg: AngleDeg = 90.0
    theta0_jitter_deg: JitterDeg = 20.0
    load_nm: Optional[float] = Field(None, ge=0.0, le=100.0,
                                     description="constant external load pulling the limb down [N m]")
    load_fraction: Optional[float] = Field(
        None, ge=0.0, le=1.0,
        description="constant load as a fraction of muscle 1's maximal isometric torque at the target")
    load_rise_s: float = Field(0.0, ge=0.0,
                               description="the load rises linearly from 0 over this time [s] "
                                           "(0: a step at t = 0)")

    @model_validator(mode="after")
    def _one_load(self):
        if self.load_nm is not None and self.load_fraction is not None:
            raise ValueError("load_nm and load_fraction: give at most one of the two")
        return self

    def needs_plant(self) -> bool:
        return self.load_fraction is not None

    def _load_at(self, plant_params, target_rad: float) -> float:
        if self.load_nm is not None:
            return float(self.load_nm)
        from neuroevo.sim.loads import max_flexor_torque_nm

        return float(self.load_fraction) * max_flexor_torque_nm(plant_params, target_rad)

    def check_plant(self, plant_params) -> None:
        if self.load_nm is None and self.load_fraction is None:
            return
        key = "load_nm" if self.load_nm is not None else "load_fraction"
        _check_load(self, plant_params, _targets_of(self),
                    lambda tg: self._load_at(plant_params, tg), key)

    def _external_load(self, t, target_rad, plant_params):
        if self.load_nm is None and self.load_fraction is None:
            return None
        load = np.full(t.shape, self._load_at(plant_params, target_rad))
        if self.load_rise_s > 0.0:
            load *= np.clip(t / self.load_rise_s, 0.0, 1.0)
        return load

    def _episode(self, rng, t, target_out, ext_out):
        tgt = _clip_angle(math.radians(self.target_deg) + _jit(rng, self.target_jitter_deg))
        th0 = _clip_angle(math.radians(self.theta0_deg) + _jit(rng, self.theta0_jitter_deg))
        target_out[:] = tgt
        return th0, 0.0


class ReachTask(TaskBase):
    """Step changes of the target between ``targets_deg`` every ``segment_s``.

    ``order: cycle`` visits the list in order from a per-episode random start;
    ``order: random`` draws each segment's target uniformly from the others.
    The limb starts at the first segment's target (plus ``theta0_jitter_deg``),
    unless ``theta0_deg`` is given.
    """

    name: Literal["reach"] = "reach"
    targets_deg: list[AngleDeg] = Field(default_factory=lambda: [60.0, 120.0], min_length=2, max_length=64)
    segment_s: float = Field(1.5, gt=0.0)
    order: Literal["cycle", "random"] = "cycle"
    theta0_deg: AngleDeg | None = None
    theta0_jitter_deg: JitterDeg = 0.0

    def _episode(self, rng, t, target_out, ext_out):
        tg = [math.radians(a) for a in self.targets_deg]
        n = len(tg)
        k = int(rng.integers(n))
        th_jit = _jit(rng, self.theta0_jitter_deg)
        n_seg = int(math.floor(t[-1] / self.segment_s)) + 1 if t.size else 1
        seq = []
        for s in range(n_seg):
            seq.append(k)
            if self.order == "cycle":
                k = (k + 1) % n
            else:
                k = (k + 1 + int(rng.integers(n - 1))) % n
        seg_of_step = np.minimum((t / self.segment_s).astype(np.int64), n_seg - 1)
        target_out[:] = np.asarray([tg[i] for i in seq])[seg_of_step]
        th0 = math.radians(self.theta0_deg) if self.theta0_deg is not None else tg[seq[0]]
        return _clip_angle(th0 + th_jit), 0.0


class TrackTask(TaskBase):
    """Follow ``center_deg + sum_i amplitudes_deg[i] sin(2 pi frequencies_hz[i] t + phase_i)``.

    Phases are uniform in [0, 2 pi) per episode and component.  The limb starts
    at rest on the trajectory's first value.
    """

    name: Literal["track"] = "track"
    center_deg: AngleDeg = 90.0
    amplitudes_deg: list[Annotated[float, Field(ge=0.0, le=89.0)]] = Field(
        default_factory=lambda: [20.0, 10.0], min_length=1, max_length=16)
    frequencies_hz: list[Annotated[float, Field(gt=0.0, le=50.0)]] = Field(
        default_factory=lambda: [0.25, 0.6], min_length=1, max_length=16)

    @model_validator(mode="after")
    def _inside(self):
        if len(self.amplitudes_deg) != len(self.frequencies_hz):
            raise ValueError(
                f"amplitudes_deg has {len(self.amplitudes_deg)} entries but frequencies_hz has "
                f"{len(self.frequencies_hz)}: one frequency per amplitude")
        swing = sum(self.amplitudes_deg)
        if self.center_deg - swing < _ANGLE_MIN_DEG or self.center_deg + swing > _ANGLE_MAX_DEG:
            raise ValueError(
                f"center_deg {self.center_deg} +/- sum(amplitudes_deg) {swing} leaves "
                f"[{_ANGLE_MIN_DEG}, {_ANGLE_MAX_DEG}] deg")
        return self

    def _episode(self, rng, t, target_out, ext_out):
        y = np.full(t.shape, math.radians(self.center_deg))
        for a, f in zip(self.amplitudes_deg, self.frequencies_hz):
            ph = rng.uniform(0.0, 2.0 * math.pi)
            y += math.radians(a) * libm.sin(2.0 * math.pi * f * t + ph)
        target_out[:] = y
        return float(y[0]), 0.0


class PerturbTask(TaskBase):
    """Hold ``target_deg`` while square torque pulses push the limb.

    Pulses start at ``first_pulse_s`` and follow every ``pulse_interval_s``, each
    onset shifted by a uniform draw in ``[0, timing_jitter_s]``; each lasts
    ``pulse_duration_s`` with amplitude ``pulse_amplitude_nm`` times a uniform
    factor in ``[1 - amplitude_jitter, 1 + amplitude_jitter]``, its sign random
    (``random_sign``) or counterclockwise (positive, toward pi).  The default
    0.01 N m is a quarter of the default limb's peak weight torque (0.040 N m)
    and 6 % of one muscle's peak torque (0.158 N m): a push the controller can
    resist.
    """

    name: Literal["perturb"] = "perturb"
    target_deg: AngleDeg = 90.0
    theta0_deg: AngleDeg | None = None
    theta0_jitter_deg: JitterDeg = 0.0
    pulse_amplitude_nm: float = Field(0.01, ge=0.0, le=1.0e3)
    amplitude_jitter: float = Field(0.0, ge=0.0, le=1.0)
    pulse_duration_s: float = Field(0.1, gt=0.0)
    pulse_interval_s: float = Field(1.0, gt=0.0)
    first_pulse_s: float = Field(1.0, ge=0.0)
    timing_jitter_s: float = Field(0.2, ge=0.0)
    random_sign: bool = True

    def _episode(self, rng, t, target_out, ext_out):
        tgt = math.radians(self.target_deg)
        th0 = math.radians(self.theta0_deg) if self.theta0_deg is not None else tgt
        th0 = _clip_angle(th0 + _jit(rng, self.theta0_jitter_deg))
        target_out[:] = tgt
        t_end = t[-1] if t.size else 0.0
        onset = self.first_pulse_s
        while onset <= t_end:
            start = onset + rng.uniform(0.0, self.timing_jitter_s)
            amp = self.pulse_amplitude_nm * rng.uniform(1.0 - self.amplitude_jitter, 1.0 + self.amplitude_jitter)
            sign = -1.0 if (self.random_sign and rng.uniform() < 0.5) else 1.0
            on = (t >= start - 1e-12) & (t < start + self.pulse_duration_s - 1e-12)
            ext_out[on] += sign * amp
            onset += self.pulse_interval_s
        return th0, 0.0


class WithdrawTask(TaskBase):
    """Move toward an obstacle and withdraw on contact.

    The plant's obstacle is on at ``obstacle_deg``, on the far side of the start
    ``theta0_deg`` (its direction follows from the two); the target lies
    ``beyond_deg`` past the obstacle.
    """

    name: Literal["withdraw"] = "withdraw"
    obstacle_deg: AngleDeg = 110.0
    theta0_deg: AngleDeg = 70.0
    theta0_jitter_deg: JitterDeg = 5.0
    beyond_deg: float = Field(30.0, gt=0.0, le=90.0)

    @model_validator(mode="after")
    def _sides(self):
        if abs(self.obstacle_deg - self.theta0_deg) <= self.theta0_jitter_deg:
            raise ValueError(
                f"theta0_deg {self.theta0_deg} +/- theta0_jitter_deg {self.theta0_jitter_deg} "
                f"reaches obstacle_deg {self.obstacle_deg}: the limb must start clear of the obstacle")
        return self

    @property
    def obstacle_dir(self) -> int:
        """+1 when the obstacle occupies theta > obstacle angle (start below it), else -1."""
        return 1 if self.obstacle_deg > self.theta0_deg else -1

    def plant_overrides(self) -> dict[str, Any]:
        return {"obstacle_enabled": True, "obstacle_angle_rad": math.radians(self.obstacle_deg),
                "obstacle_dir": self.obstacle_dir}

    def _episode(self, rng, t, target_out, ext_out):
        th0 = _clip_angle(math.radians(self.theta0_deg) + _jit(rng, self.theta0_jitter_deg))
        target_out[:] = _clip_angle(math.radians(self.obstacle_deg + self.obstacle_dir * self.beyond_deg))
        return th0, 0.0


class RampTask(TaskBase):
    """Hold ``target_deg`` while an external load rises slowly and falls back.

    The load (a torque pulling the limb down, as ``hold``'s) is
    ``peak_fraction * T_max(target) * r(t)`` with ``T_max`` muscle 1's maximal
    isometric torque at the episode's target (:mod:`neuroevo.sim.loads`) and
    ``r`` a trapezoid of the step start time ``t = k dt``: 0 until
    ``start_s``, rising linearly to 1 over ``rise_s``, 1 for ``plateau_s``,
    falling linearly to 0 over ``fall_s``, then 0.  ``plateau_s = 0`` (the
    default) makes it a triangle.  ``rise_s`` and ``fall_s`` default to each
    other, and when neither is given to half of what ``start_s`` and
    ``plateau_s`` leave of ``duration_s`` (a symmetric ramp filling the
    episode).  It must fit in ``duration_s``.  This is the slowly rising
    contraction that recruitment thresholds are measured with (Milner-Brown,
    Stein & Yemm 1973): the muscle-1 force at each unit's onset on the rising
    side.

    Defaults: 90 deg target and start, the start jittered by +-5 deg per
    episode (``theta0_jitter_deg``; 0 makes every episode the same whatever
    the seed, as the ``analyze`` probe has it), 0.6 of ``T_max`` (0.094 N m
    with the default plant; with the weight, 0.86 of ``T_max`` at the peak),
    10 s up and 10 s down in a 20 s episode.  A peak beyond the holding
    capacity is refused (one-line error, exit 2).
    """

    name: Literal["ramp"] = "ramp"
    duration_s: float = Field(20.0, gt=0.0, le=3600.0, description="episode length [s]")
    target_deg: AngleDeg = 90.0
    target_jitter_deg: JitterDeg = 0.0
    theta0_deg: AngleDeg = 90.0
    theta0_jitter_deg: JitterDeg = 5.0
    peak_fraction: float = Field(0.6, gt=0.0, le=1.0,
                                 description="peak load as a fraction of muscle 1's maximal "
                                             "isometric torque at the target")
    start_s: float = Field(0.0, ge=0.0, description="load 0 until then [s]")
    rise_s: Optional[float] = Field(
        None, gt=0.0, description="rise from 0 to the peak [s] (default: fall_s, or half of "
                                  "duration_s - start_s - plateau_s)")
    plateau_s: float = Field(0.0, ge=0.0, description="time at the peak [s] (0: a triangle)")
    fall_s: Optional[float] = Field(
        None, gt=0.0, description="fall from the peak to 0 [s] (default: rise_s, or half of "
                                  "duration_s - start_s - plateau_s)")

    @model_validator(mode="after")
    def _fits(self):
        if self.rise_s is None and self.fall_s is None \
                and self.start_s + self.plateau_s >= self.duration_s:
            raise ValueError(f"start_s + plateau_s ({self.start_s + self.plateau_s:g} s) leaves no "
                             f"time of duration_s ({self.duration_s:g} s) for the rise and fall")
        end = self.start_s + self.rise_time_s + self.plateau_s + self.fall_time_s
        if end > self.duration_s * (1.0 + 1e-12):
            raise ValueError(f"the ramp (start_s + rise_s + plateau_s + fall_s = {end:g} s) must "
                             f"fit in duration_s ({self.duration_s:g} s)")
        return self

    @property
    def rise_time_s(self) -> float:
        """The rise [s] as resolved (class doc)."""
        if self.rise_s is not None:
            return float(self.rise_s)
        if self.fall_s is not None:
            return float(self.fall_s)
        return 0.5 * (self.duration_s - self.start_s - self.plateau_s)

    @property
    def fall_time_s(self) -> float:
        """The fall [s] as resolved (class doc)."""
        return float(self.fall_s) if self.fall_s is not None else self.rise_time_s

    def needs_plant(self) -> bool:
        return True

    def profile(self, t) -> np.ndarray:
        """``r(t)`` in [0, 1] at times ``t`` [s] (the trapezoid of the class doc)."""
        t = np.asarray(t, dtype=np.float64)
        rise = self.rise_time_s
        t2 = self.start_s + rise + self.plateau_s
        up = np.clip((t - self.start_s) / rise, 0.0, 1.0)
        down = np.clip(1.0 - (t - t2) / self.fall_time_s, 0.0, 1.0)
        return np.where(t < t2, up, down)

    def check_plant(self, plant_params) -> None:
        from neuroevo.sim.loads import max_flexor_torque_nm

        _check_load(self, plant_params, _targets_of(self),
                    lambda tg: self.peak_fraction * max_flexor_torque_nm(plant_params, tg),
                    "peak_fraction")

    def _episode(self, rng, t, target_out, ext_out):
        tgt = _clip_angle(math.radians(self.target_deg) + _jit(rng, self.target_jitter_deg))
        th0 = _clip_angle(math.radians(self.theta0_deg) + _jit(rng, self.theta0_jitter_deg))
        target_out[:] = tgt
        return th0, 0.0

    def _external_load(self, t, target_rad, plant_params):
        from neuroevo.sim.loads import max_flexor_torque_nm

        peak = self.peak_fraction * max_flexor_torque_nm(plant_params, target_rad)
        return peak * self.profile(t)




#: The task models by name.
TASKS: dict[str, type[TaskBase]] = {
    "hold": HoldTask, "reach": ReachTask, "track": TrackTask, "perturb": PerturbTask, "withdraw": WithdrawTask,
    "ramp": RampTask, "levels": LevelsTask, "force_ramp": ForceRampTask,
}

#: Discriminated union of the task models, keyed on ``name`` (for the experiment schema).
TaskConfig = Annotated[
    Union[HoldTask, ReachTask, TrackTask, PerturbTask, WithdrawTask, RampTask, LevelsTask,
          ForceRampTask],
    Field(discriminator="name")]

_ADAPTER = TypeAdapter(TaskConfig)


def make_task(d: dict | TaskBase, where: str = "task") -> TaskBase:
    """A validated task model from a dict (YAML section); bad input -> :class:`UserError` naming the key."""
    if isinstance(d, TaskBase):
        return d
    if not isinstance(d, dict):
        raise UserError(f"{where}: expected a mapping with a 'name' key, got {type(d).__name__}")
    name = d.get("name")
    if name not in TASKS:
        raise UserError(f"{where}.name: unknown task {name!r}; expected one of {', '.join(TASKS)}")
    try:
        return _ADAPTER.validate_python(d)
    except ValidationError as e:
        err = e.errors()[0]
        loc = ".".join(str(p) for p in err["loc"] if p != name)
        key = f"{where}.{loc}" if loc else where
        msg = err["msg"].removeprefix("Value error, ")
        got = "" if err["type"] == "value_error" else f" (got {err.get('input')!r})"
        raise UserError(f"{key}: {msg}{got}") from None
