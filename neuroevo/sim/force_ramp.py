"""The ``force_ramp`` task: a slowly rising and falling isometric force target.

It is the force task's counterpart of the ``ramp`` task, and the probe on which
the recruitment thresholds of a controller evolved on the ``levels`` task are
measured (:data:`neuroevo.sim.probes.PROBES` ``"force_ramp"``).  The limb rests
on the support at ``angle_deg`` as in ``levels`` (the plant's obstacle; muscle
1's length is fixed, so its force is the controlled quantity), and the command
neurons are told the wanted force as ``levels`` tells them: the "target angle"
``r(t) * pi`` [rad], ``r`` the target as a fraction of ``F1_max`` (muscle 1's
isometric force with every unit tetanised at nominal C0 at the support angle,
:func:`neuroevo.sim.loads.flexor_forces`).  A controller evolved on ``levels``
therefore sees a ramp through the very levels it was trained on.

``r(t)`` is a triangle: ``peak_fraction * t / rise_s`` up to the peak, then back
to 0 over ``fall_s`` (each by default half of ``duration_s``).  The episodes do
not depend on the seed: a ramp has nothing to draw.  Recruitment thresholds are the muscle-1 force at each
unit's onset on the rising side (Milner-Brown, Stein & Yemm 1973), as for the
``ramp`` probe.

Score (``force_ref``): the relative error ``(F_1 - r F1_max) / (r F1_max)`` on
the steps where ``r`` is at least ``score_from`` (default 0.02, the lowest
``levels`` level), so the near-zero start, where a relative error has no
meaning, is not counted.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Literal, Optional

import numpy as np
from pydantic import Field, model_validator

from neuroevo.errors import UserError
from neuroevo.sim.task_base import AngleDeg, Episodes, SupportTask

__all__ = ["ForceRampTask"]


class ForceRampTask(SupportTask):
    """Isometric force ramp on the support (module docstring): 0 -> ``peak_fraction`` of
    ``F1_max`` over ``rise_s`` [s], back to 0 over ``fall_s`` [s]."""

    name: Literal["force_ramp"] = "force_ramp"
    episodes: int = Field(1, ge=1, le=100_000, description="episodes per individual per generation")
    duration_s: float = Field(20.0, gt=0.0, le=3600.0, description="episode length [s]")
    angle_deg: AngleDeg = Field(90.0, description="joint angle of the support the limb rests on [deg]")
    peak_fraction: float = Field(0.25, gt=0.0, lt=1.0,
                                 description="peak force, a fraction of muscle 1's maximal isometric force")
    rise_s: Optional[float] = Field(None, gt=0.0, description="rise from 0 to the peak [s] "
                                    "(default: half of duration_s)")
    fall_s: Optional[float] = Field(None, gt=0.0, description="fall from the peak to 0 [s] "
                                    "(default: half of duration_s)")
    score_from: float = Field(0.02, ge=0.0, lt=1.0,
                              description="steps whose target is below this fraction of F1_max are not scored")

    @model_validator(mode="after")
    def _fits(self):
        if self.rise_time_s + self.fall_time_s > self.duration_s * (1.0 + 1e-12):
            raise ValueError(f"rise_s + fall_s ({self.rise_time_s + self.fall_time_s:g} s) must fit "
                             f"in duration_s ({self.duration_s:g} s)")
        return self

    @property
    def rise_time_s(self) -> float:
        """The rise [s] as resolved (``rise_s``, else half of ``duration_s``)."""
        return float(self.rise_s) if self.rise_s is not None else 0.5 * self.duration_s

    @property
    def fall_time_s(self) -> float:
        """The fall [s] as resolved (``fall_s``, else half of ``duration_s``)."""
        return float(self.fall_s) if self.fall_s is not None else 0.5 * self.duration_s

    def check_plant(self, plant_params) -> None:
        """UserError when the peak force would lift the limb off its support (as ``levels``)."""
        from neuroevo.sim.loads import support_press_nm

        press, f1 = support_press_nm(plant_params, self.angle_rad, self.peak_fraction)
        if not press > 0.0:
            raise UserError(
                f"task.peak_fraction: a peak of {self.peak_fraction:g} of muscle 1's maximal force "
                f"({self.peak_fraction * f1:.4g} N) lifts the limb off its support at "
                f"{self.angle_deg:g} deg; lower it")

    def profile(self, t: np.ndarray) -> np.ndarray:
        """The target ``r(t)`` ``(n_steps,)``, a fraction of ``F1_max``, at step starts ``t`` [s]."""
        rise, fall = self.rise_time_s, self.fall_time_s
        up = self.peak_fraction * t / rise
        down = self.peak_fraction * (1.0 - (t - rise) / fall)
        return np.clip(np.where(t <= rise, up, down), 0.0, None)

    def _episode(self, rng, t, target_out, ext_out):
        target_out[:] = self.profile(t) * math.pi
        return self.angle_rad, 0.0

    def make_episodes(self, seed: int, generation: int, dt: float, plant=None) -> Episodes:
        """As :meth:`TaskBase.make_episodes`, plus ``force_ref`` = ``r F1_max`` [N] where
        ``r >= score_from``, 0 (not scored) elsewhere."""
        ep = super().make_episodes(seed, generation, dt, plant=plant)
        r = self.profile(np.arange(ep.n_steps) * float(dt))
        ref = np.where(r >= self.score_from, r * self.f1_max_n(plant), 0.0)
        return dataclasses.replace(ep, force_ref=np.repeat(ref[None, :], ep.n_episodes, axis=0))
