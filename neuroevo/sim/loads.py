"""External loads of the ``hold`` and ``ramp`` tasks: how strong the limb is at an angle.

Sign convention (the plant's, ``plant.step.net_torque``): torques are
counterclockwise-positive, i.e. positive toward theta = pi, the direction
gravity pulls.  A task *load* is a positive external torque: it pulls the limb
down (extends it), so muscle 1, the flexor that lifts the limb, must hold it.

Two figures at a joint angle ``theta`` [rad], both for the plant's nominal
state (every C0 at its nominal value, no desensitization) and an isometric
contraction (the limb at rest at ``theta``):

- :func:`max_flexor_torque_nm` ``T_max(theta)``: muscle 1's clockwise torque
  (seed (4a)) with every one of its units tetanised: ``L1 sin(phi) F1`` with
  ``F1 = f * g_to_N * (A(l1/l0) * sum_u C0_nom,u + T_PEC,1(l1))`` (seed (41),
  (30), (10a)/(10b), (16)).  In an isometric tetanus each unit's Q_C tends to
  C0 (38) and its SEC tension to T_C = Q_C A (the Hill branch's fixed point,
  (35)-(37)), so this is the steady force of muscle 1 at that length, passive
  tension included.  This is "the limb's maximal isometric torque" that
  ``load_fraction`` and ``peak_fraction`` are fractions of.
- :func:`holding_capacity_nm` ``C(theta)``: the largest load the limb can hold
  at ``theta``: ``-T_L`` of seed (5) (``net_torque``) with muscle 1 at its
  maximal force, muscle 2 passive (PEC only) and no load, i.e.
  ``T_max - T_weight + T_spring - T_2,passive - T_stop`` at rest.  A load above
  it cannot be held even by a fully recruited flexor, however the controller
  fires (it is refused with a one-line error, exit status 2).

Both are computed from the plant's own laws (``plant.geometry.geometry``,
``plant.muscle.tension_length`` and ``pec_tension``, ``plant.step.net_torque``);
tests/sim/test_loads.py checks them against a simulation: muscle 1 tetanised
against a stop on the flexion side (an isometric dynamometer) stays pressed
against it under a load 4 % below ``C`` and leaves it under one 4 % above, at
30, 60 and 90 deg, and its force settles within 1 % of ``F1_max``.  (The
plant's dynamics make that margin: the limb chatters on the stop, and at
120 deg, on the descending limb of A, a load 5 % below ``C`` already loses
contact now and then.)

With the default plant at 90 deg: ``T_max`` = 0.1564 N m, the weight 0.0405 N m
(26 % of ``T_max``), ``C`` = 0.1159 N m (74 % of ``T_max``).
"""

from __future__ import annotations

import math

import numpy as np

from plant import layout as L
from plant.geometry import geometry
from plant.muscle import pec_tension, tension_length
from plant.step import net_torque

__all__ = ["flexor_forces", "max_flexor_torque_nm", "holding_capacity_nm"]

M_TO_CM = 100.0


def flexor_forces(plant_params, theta_rad: float) -> tuple[float, float]:
    """``(F1_max, F2_passive)`` [N] at rest at ``theta_rad``: muscle 1 tetanised at nominal C0
    (isometric), muscle 2 passive (its PEC tension only)."""


    pj, pmu, pm = plant_params.kernel_arrays()
    g = geometry(float(theta_rad), pj[L.PJ_L1], pj[L.PJ_L2], pj[L.PJ_L3], pj[L.PJ_RHO1],
                 pj[L.PJ_RHO3])
    l1 = g[4] * M_TO_CM
    l2 = g[5] * M_TO_CM
    A1, _ = tension_length(l1, pm[0, L.PM_L0])                       # seed (10b)
    c0_sum = float(np.sum(pmu[L.PMU_C0_NOM][pmu[L.PMU_MUSCLE] == 0.0]))  # [gf], nominal C0
    tp1, _ = pec_tension(l1, pm[0, L.PM_L0], pm[0, L.PM_KPEC0], pm[0, L.PM_ALPHA])  # seed (16)
    tp2, _ = pec_tension(l2, pm[1, L.PM_L0], pm[1, L.PM_KPEC0], pm[1, L.PM_ALPHA])
    scale = pj[L.PJ_FMULT] * pj[L.PJ_GF_TO_N]                         # seed (41)
    return scale * (A1 * c0_sum + tp1), scale * tp2


def support_press_nm(plant_params, theta_rad: float, f1_fraction: float) -> tuple[float, float]:
    """``(press, F1_max)``: the net torque [N m] still pressing the limb down onto a support
    at ``theta_rad`` when muscle 1 pulls ``f1_fraction`` of ``F1_max`` (:func:`flexor_forces`,
    [N]) and muscle 2 its passive tension there (seed (41)-(44) via ``net_torque``); the limb
    stays on the support while ``press > 0``.  The isometric force tasks' support check."""
    f1, f2 = flexor_forces(plant_params, theta_rad)
    pj = plant_params.kernel_arrays().pj
    g = geometry(theta_rad, pj[L.PJ_L1], pj[L.PJ_L2], pj[L.PJ_L3], pj[L.PJ_RHO1], pj[L.PJ_RHO3])
    press = float(net_torque(pj, theta_rad, 0.0, f1_fraction * f1, f2, g[0], g[2], g[10], 0.0)[0])
    return press, f1


def max_flexor_torque_nm(plant_params, theta_rad: float) -> float:
    """``T_max(theta)`` [N m]: muscle 1's isometric torque, all its units tetanised (module doc)."""

    pj = plant_params.kernel_arrays().pj
    sphi = geometry(float(theta_rad), pj[L.PJ_L1], pj[L.PJ_L2], pj[L.PJ_L3], pj[L.PJ_RHO1],
                    pj[L.PJ_RHO3])[0]
    f1, _ = flexor_forces(plant_params, theta_rad)
    return float(pj[L.PJ_L1] * f1 * sphi)                             # seed (4a)


def holding_capacity_nm(plant_params, theta_rad: float) -> float:
    """``C(theta)`` [N m]: the largest external (extending) load held at ``theta`` (module doc)."""

    pj = plant_params.kernel_arrays().pj
    th = float(theta_rad)
    g = geometry(th, pj[L.PJ_L1], pj[L.PJ_L2], pj[L.PJ_L3], pj[L.PJ_RHO1], pj[L.PJ_RHO3])
    f1, f2 = flexor_forces(plant_params, th)
    tl = net_torque(pj, th, 0.0, f1, f2, g[0], g[2], g[10], 0.0)[0]   # seed (5), no load
    cap = -float(tl)
    return cap if math.isfinite(cap) else 0.0
