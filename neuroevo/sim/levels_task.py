"""The ``levels`` task: hold a sequence of isometric force levels on a support (issue 20
section 5), optionally a cyclic target around each level (``cycle_hz``); the class
docstring has the whole definition.  Registered with the other tasks in
:mod:`neuroevo.sim.tasks` (which re-exports it)."""

from __future__ import annotations

import math
from typing import Annotated, Literal, Optional

import numpy as np
from pydantic import Field, ValidationInfo, field_validator, model_serializer, model_validator

from plant import libm
from neuroevo.errors import UserError
from neuroevo.sim.task_base import AngleDeg, Episodes, SupportTask, episode_rng

__all__ = ["LevelsTask", "CYCLE_HZ_MAX", "CYCLE_AMPLITUDE_DEFAULT"]

#: Upper bound of ``task.cycle_hz`` [Hz]: the Nyquist frequency of the default 10 ms plant step
#: (a finer step still allows no more: a muscle's force cannot follow a faster cycle anyway).
CYCLE_HZ_MAX = 50.0
#: ``task.cycle_amplitude`` of a cyclic level that leaves it unset [-].
CYCLE_AMPLITUDE_DEFAULT = 0.5


class LevelsTask(SupportTask):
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
