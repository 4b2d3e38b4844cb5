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
from pydantic import (Field, TypeAdapter, ValidationError, ValidationInfo, field_validator,
                      model_serializer, model_validator)

from plant import libm
from neuroevo.errors import UserError
from neuroevo.sim.task_base import (  # re-exported: the shared part of every task
    TASK_STREAM, _ANGLE_MAX_DEG, _ANGLE_MIN_DEG, AngleDeg, Episodes, JitterDeg, TaskBase,
    _check_load, _clip_angle, _jit, _targets_of, episode_rng,
)
from neuroevo.sim.force_ramp import ForceRampTask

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


#: Upper bound of ``task.cycle_hz`` [Hz]: the Nyquist frequency of the default 10 ms plant step
#: (a finer step still allows no more: a muscle's force cannot follow a faster cycle anyway).
CYCLE_HZ_MAX = 50.0
#: ``task.cycle_amplitude`` of a cyclic level that leaves it unset [-].
CYCLE_AMPLITUDE_DEFAULT = 0.5


class LevelsTask(TaskBase):
    """Hold a sequence of force levels isometrically: the limb rests on a support.

    Isometric by a support, not a clamp: the plant's obstacle (the compliant stop of
    ``withdraw``, :func:`plant.mechanics.obstacle_torque`) is switched on at
    ``angle_deg`` on the extension side (it occupies theta > angle: a table under
    the limb), the limb starts on it at rest, and gravity (plus ``load_nm``, an
    optional constant torque pressing the limb down) keeps it there as long as
    muscle 1 (the flexor, which lifts the limb) pulls less than the weight.  The
    joint angle then stays within the support's indentation (weight / stiffness:
    8 mrad at 90 deg with the default plant), so muscle 1's length is fixed and its
    force ``F_1`` (seed (41), passive tension included) is the controlled quantity.
    A level whose force would lift the limb off the support is refused (one line,
    exit 2): at 90 deg the weight is 0.26 of muscle 1's maximal torque, the highest
    default level 0.20.  A clamp would need a new plant mode; the support needs
    none, and its contact force is what a force transducer under the limb reads.

    Levels ``force_levels`` are fractions of ``F1_max``, muscle 1's isometric force with
    every unit tetanised at nominal C0 at ``angle_deg``
    (:func:`neuroevo.sim.loads.flexor_forces`; 6.31 N at 90 deg), each in (0, 1).
    An episode is ``duration_s / (len(force_levels) * level_s)`` rounds (a whole number; by
    default ``level_s = duration_s / len(force_levels)``, one round: 4 s each in the default 16 s);
    each round holds every level once for ``level_s``, in an order drawn per
    episode and round (``rng.permutation`` of the episode's stream,
    :func:`episode_rng`).  The command neurons are told the target force as their
    "target angle" ``target / F1_max * pi`` [rad] (the drive proportional to the wanted
    force: ``level * pi`` for a constant level; the trace's ``target`` column carries it).

    Cyclic levels (``cycle_hz`` > 0; Lai, Biewener & Wakeling 2018's fast task against a
    slow isometric one of the same mean): the target on step ``k`` of a level is
    ``level F1_max (1 + a sin(2 pi f t_in))`` with ``f = cycle_hz``, ``a =
    cycle_amplitude`` (default 0.5) and ``t_in = k_in dt`` the start of the step measured
    from the start of its level (``k_in`` the step within the level, as ``t`` of every
    task is the step's start).  Phase 0 at the start of every level: each level begins
    at its mean, so the jump from one level to the next is the constant task's, and
    every level, whatever its place in the drawn order, meets the same phases at the same
    time into it (the phase does not depend on the order, which would otherwise make
    one level's scored window start at a trough and another's at a crest).  When
    ``f (level_s - level_settle_s)`` is a whole number (3 Hz over the default 3 s: 9
    cycles) the scored window holds whole cycles and the target's mean over it is the
    level.  The command neurons are told the instantaneous target, so a controller can
    follow the cycle.  ``cycle_hz = 0`` (the default) is the constant level, bit for bit.

    Score (the kernels' ``error_rms``, the ``error`` fitness term): the RMS of the
    relative error ``(F_1 - target) / (level F1_max)`` over every step at or
    after ``level_settle_s`` into its level (default a quarter of ``level_s``: 1 s).
    The normaliser is the level's mean force ``level F1_max``, not the instantaneous
    target: dividing by the target would weigh an error near a trough (target
    ``level F1_max (1 - a)``) ``(1 + a) / (1 - a)`` times (3 at ``a = 0.5``) more than
    the same error at a crest, and would blow up as ``a`` nears 1, so the phases
    would not count alike; with the mean, a force stuck at the mean scores
    ``a / sqrt(2)`` over whole cycles (the RMS of ``a sin``), whatever the level.
    For a constant level the two are the same.  Every level has the same number of
    scored steps, so the score is ``sqrt(mean over levels of each level's mean squared
    relative error)``: low levels weigh as much as high ones (Senn et al. 1997).
    ``settle_s`` keeps its meaning for the other metrics (the ``force_cv`` window
    starts there).
    """

    name: Literal["levels"] = "levels"
    duration_s: float = Field(16.0, gt=0.0, le=3600.0, description="episode length [s]")
    force_levels: list[Annotated[float, Field(gt=0.0, lt=1.0)]] = Field(
        default_factory=lambda: [0.02, 0.05, 0.10, 0.20], min_length=1, max_length=64,
        description="force levels, fractions of muscle 1's maximal isometric force, each in (0, 1)")
    level_s: Optional[float] = Field(
        None, gt=0.0, description="time each level is held [s] (default: duration_s / "
                                  "len(force_levels), one round filling the episode)")
    level_settle_s: Optional[float] = Field(
        None, ge=0.0, description="unscored start of each level [s] (default: a quarter of "
                                  "level_s)")
    angle_deg: AngleDeg = Field(90.0, description="joint angle of the support the limb rests on [deg]")
    load_nm: float = Field(0.0, ge=0.0, le=100.0,
                           description="constant torque pressing the limb onto the support [N m]")
    cycle_hz: float = Field(
        0.0, ge=0.0, lt=CYCLE_HZ_MAX, allow_inf_nan=False,
        description="frequency of a cyclic target around each level [Hz] (0: a constant "
                    f"level; below {CYCLE_HZ_MAX:g} Hz and below the plant step's Nyquist "
                    "frequency 1/(2 dt))")
    cycle_amplitude: Optional[float] = Field(
        None, ge=0.0, lt=1.0, allow_inf_nan=False,
        description="amplitude of the cyclic target, a fraction of the level, in [0, 1) "
                    "(default 0.5 when cycle_hz > 0; 0 or unset when cycle_hz is 0)")

    @model_validator(mode="before")
    @classmethod
    def _default_amplitude(cls, d):
        # the resolved amplitude goes into the config (and its hash): an unset amplitude of a
        # cyclic task is the same experiment as one that writes the default 0.5
        if isinstance(d, dict) and d.get("cycle_amplitude") is None:
            try:
                hz = float(d.get("cycle_hz", 0.0))
            except (TypeError, ValueError):
                return d                                  # the field's own check names it
            if hz > 0.0:
                d = {**d, "cycle_amplitude": CYCLE_AMPLITUDE_DEFAULT}
        return d

    @field_validator("cycle_amplitude")
    @classmethod
    def _amplitude_needs_a_cycle(cls, v, info: ValidationInfo):
        hz = info.data.get("cycle_hz")
        if v is not None and v != 0.0 and hz is not None and hz == 0.0:
            raise ValueError(f"a cycle amplitude ({v:g}) needs task.cycle_hz > 0; with cycle_hz 0 "
                             "(a constant level) leave it unset or 0")
        return v

    @model_serializer(mode="wrap")
    def _omit_constant_cycle(self, handler):
        # a constant level writes no cycle keys: configs (and config_hash) of the levels
        # experiments made before these keys existed stay as they were
        d = handler(self)
        if isinstance(d, dict) and self.cycle_hz == 0.0:
            d.pop("cycle_hz", None)
            d.pop("cycle_amplitude", None)
        return d

    @model_validator(mode="after")
    def _rounds(self):
        rounds = self.duration_s / (len(self.force_levels) * self.level_time_s)
        if rounds < 1.0 - 1e-9 or abs(rounds - round(rounds)) > 1e-9:
            raise ValueError(f"duration_s ({self.duration_s:g} s) must be a whole number of rounds "
                             f"of len(force_levels) * level_s = {len(self.force_levels) * self.level_time_s:g} s")
        if self.level_settle_time_s >= self.level_time_s:
            raise ValueError(f"level_settle_s ({self.level_settle_time_s:g}) must be less than "
                             f"level_s ({self.level_time_s:g})")
        return self

    @property
    def level_time_s(self) -> float:
        """Each level's duration [s] as resolved (``level_s``, else ``duration_s / len(force_levels)``)."""
        return float(self.level_s) if self.level_s is not None else self.duration_s / len(self.force_levels)

    @property
    def level_settle_time_s(self) -> float:
        """The unscored start of each level [s] as resolved (default a quarter of the level)."""
        return (float(self.level_settle_s) if self.level_settle_s is not None
                else 0.25 * self.level_time_s)

    @property
    def angle_rad(self) -> float:
        return math.radians(self.angle_deg)

    @property
    def amplitude(self) -> float:
        """The cycle's amplitude ``a`` as resolved [-]: ``cycle_amplitude``, 0 for a constant level."""
        return float(self.cycle_amplitude) if self.cycle_hz > 0.0 and self.cycle_amplitude else 0.0

    def _check_cycle(self, dt: float) -> None:
        """UserError when the cycle is not below the Nyquist frequency of the plant step ``dt`` [s]."""
        if self.cycle_hz > 0.0 and not 2.0 * self.cycle_hz * dt < 1.0:
            raise UserError(f"task.cycle_hz: must be below the Nyquist frequency 1/(2 dt) = "
                            f"{0.5 / dt:g} Hz of the plant step dt = {dt:g} s, got {self.cycle_hz:g}")

    def shape(self, within: np.ndarray, dt: float) -> np.ndarray:
        """The target over its level's mean, ``1 + a sin(2 pi f k_in dt)`` [-], at the steps
        ``within`` ``(n_steps,)`` (each step's index within its level); ones for a constant
        level (class doc)."""
        if self.cycle_hz == 0.0:
            return np.ones(within.shape)
        return 1.0 + self.amplitude * libm.sin(2.0 * math.pi * self.cycle_hz * (within * float(dt)))

    def plant_overrides(self) -> dict[str, Any]:
        return {"obstacle_enabled": True, "obstacle_angle_rad": self.angle_rad, "obstacle_dir": 1}

    def needs_plant(self) -> bool:
        return True

    def f1_max_n(self, plant_params) -> float:
        """``F1_max`` [N] at the support angle (class doc)."""
        from neuroevo.sim.loads import flexor_forces

        return float(flexor_forces(plant_params, self.angle_rad)[0])

    def check_plant(self, plant_params) -> None:
        from neuroevo.sim.loads import support_press_nm

        self._check_cycle(float(plant_params.dt_s))
        top = max(self.force_levels)
        peak = top * (1.0 + self.amplitude)   # a cyclic level's crest; the level itself if constant
        press, f1 = support_press_nm(plant_params, self.angle_rad, peak)
        press += self.load_nm
        if not press > 0.0:
            what = (f"the level {top:g} of muscle 1's maximal force ({top * f1:.4g} N)"
                    if self.amplitude == 0.0 else
                    f"the level {top:g} at its cycle's crest ({peak:g} = level * (1 + "
                    f"cycle_amplitude) of muscle 1's maximal force, {peak * f1:.4g} N)")
            raise UserError(
                f"task.force_levels: {what} lifts the limb off its support at {self.angle_deg:g} deg "
                f"(it would leave {press:.4g} N m pressing the limb down, <= 0); lower it, lower "
                f"task.cycle_amplitude or raise task.load_nm")

    def order(self, rng: np.random.Generator) -> np.ndarray:
        """Indices into ``force_levels`` of every level segment of an episode ``(n_segments,)``: one
        ``rng.permutation`` per round (drawn first from the episode's stream)."""
        n = len(self.force_levels)
        rounds = int(round(self.duration_s / (n * self.level_time_s)))
        return np.concatenate([rng.permutation(n) for _ in range(rounds)])

    def _segments(self, n_steps: int, dt: float, n_seg: int):
        """``(segment index, step within its segment)`` of every step, ``(n_steps,)`` int64 each:
        step ``k`` (starting at ``k dt``) lies in segment ``k // round(level_s / dt)``."""
        per = max(1, int(round(self.level_time_s / dt)))
        k = np.arange(n_steps)
        seg = np.minimum(k // per, n_seg - 1)
        return seg, k - seg * per

    def _external_load(self, t, target_rad, plant_params):
        return np.full(t.shape, float(self.load_nm)) if self.load_nm > 0.0 else None

    def _episode(self, rng, t, target_out, ext_out):
        lv = np.asarray(self.force_levels)[self.order(rng)]
        dt = float(t[1] - t[0]) if t.shape[0] > 1 else self.level_time_s
        seg, within = self._segments(t.shape[0], dt, lv.shape[0])
        if self.cycle_hz == 0.0:
            target_out[:] = lv[seg] * math.pi
        else:
            target_out[:] = lv[seg] * self.shape(within, dt) * math.pi
        return self.angle_rad, 0.0

    def make_episodes(self, seed: int, generation: int, dt: float, plant=None) -> Episodes:
        """As :meth:`TaskBase.make_episodes`, plus ``force_ref`` ``(n_episodes, n_steps)``: the
        target force ``level F1_max (1 + a sin(...))`` [N] (``level F1_max`` for a constant
        level) on the scored steps of each level (``level_settle_s`` after its start and
        later), 0 elsewhere; and for a cyclic level ``force_norm``, the level's mean force
        ``level F1_max`` [N] on the same steps (the error's normaliser; None for a constant
        level, whose normaliser is ``force_ref`` itself)."""
        import dataclasses

        self._check_cycle(float(dt))
        ep = super().make_episodes(seed, generation, dt, plant=plant)
        f1 = self.f1_max_n(plant)
        g = int(generation) if self.resample_each_generation else 0
        ref = np.zeros((ep.n_episodes, ep.n_steps))
        norm = np.zeros((ep.n_episodes, ep.n_steps)) if self.cycle_hz > 0.0 else None
        for e in range(ep.n_episodes):
            lv = np.asarray(self.force_levels)[self.order(episode_rng(seed, g, e))]  # the same draws
            seg, within = self._segments(ep.n_steps, float(dt), lv.shape[0])
            scored = within >= int(round(self.level_settle_time_s / dt))
            if norm is None:
                ref[e] = np.where(scored, lv[seg] * f1, 0.0)
            else:
                mean = lv[seg] * f1
                ref[e] = np.where(scored, mean * self.shape(within, float(dt)), 0.0)
                norm[e] = np.where(scored, mean, 0.0)
        return dataclasses.replace(ep, force_ref=ref, force_norm=norm)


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
