"""The plant's kernel arrays: :class:`PlantArrays` and how a parameter set fills them.

:func:`build_kernel_arrays` lays a :class:`plant.params.PlantParams` out as the arrays
of ``plant/layout.py`` (their units included: time constants in seconds);
``PlantParams.kernel_arrays()`` caches its result and hands out copies.  Split from
``plant/params.py`` (issue 23): the same code, moved.
"""
from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from plant import layout as L
from plant import libm
from plant.formulas import GF_TO_N

__all__ = ["PlantArrays", "build_kernel_arrays"]


class PlantArrays(NamedTuple):
    """Kernel arrays of one parameter set, laid out per ``plant/layout.py``.

    pj:  ``(NPJ,)`` float64, joint / scalar parameters (``PJ_*``), SI.
    pmu: ``(NPMU, n_mu)`` float64, per-motor-unit parameters (``PMU_*``), gf/cm/s;
         one row per field.
    pm:  ``(2, NPM)`` float64, per-muscle parameters (``PM_*``), gf/cm.
    """
    pj: np.ndarray
    pmu: np.ndarray
    pm: np.ndarray


def build_kernel_arrays(p: Any) -> PlantArrays:
    """The read-only arrays of ``plant/layout.py`` for the parameter set ``p``
    (a :class:`plant.params.PlantParams`): ``pj (NPJ,)``, ``pmu (NPMU, n_mu)``,
    ``pm (2, NPM)``, float64, C-contiguous."""
    pj = np.zeros(L.NPJ, dtype=np.float64)
    pj[L.PJ_DT] = p.dt_s
    pj[L.PJ_L1] = p.L1_m
    pj[L.PJ_L2] = p.L2_m
    pj[L.PJ_L3] = p.L3_m
    pj[L.PJ_L4] = p.L4_m
    pj[L.PJ_MASS] = p.mass_kg
    pj[L.PJ_G] = p.g_m_per_s2
    pj[L.PJ_LCOM] = p.L_com_m
    pj[L.PJ_IJ] = p.I_j_kgm2
    pj[L.PJ_KS] = p.K_s_Nm_per_rad
    pj[L.PJ_BS] = p.B_s_Nms_per_rad
    pj[L.PJ_CHI] = p.chi_rad
    pj[L.PJ_FMULT] = p.force_multiplier
    pj[L.PJ_GF_TO_N] = GF_TO_N
    pj[L.PJ_RHO1] = p.rho1
    pj[L.PJ_RHO3] = p.rho3
    pj[L.PJ_DESENS_EPS] = p.desens_eps
    pj[L.PJ_DPRIME_FD] = 1.0 if p.dprime == "finite_difference" else 0.0
    pj[L.PJ_FD_H] = p.fd_h_rad
    pj[L.PJ_STOP0] = 1.0 if p.stop_at_zero else 0.0
    pj[L.PJ_OBS_ON] = 1.0 if p.obstacle_enabled else 0.0
    pj[L.PJ_OBS_ANGLE] = p.obstacle_angle_rad
    pj[L.PJ_OBS_DIR] = float(p.obstacle_dir)
    pj[L.PJ_OBS_K] = p.obstacle_stiffness_Nm_per_rad
    pj[L.PJ_OBS_B] = p.obstacle_damping_Nms_per_rad
    pj[L.PJ_OBS_ARM] = p.obstacle_arm_resolved_m
    pj[L.PJ_G_IA_V] = p.gain_Ia_velocity_Hz_per_m_per_s
    pj[L.PJ_G_IA_L] = p.gain_Ia_stretch_Hz_per_m
    pj[L.PJ_G_IB] = p.gain_Ib_Hz_per_N
    pj[L.PJ_G_II] = p.gain_II_Hz_per_m
    pj[L.PJ_G_III] = p.gain_III_Hz_per_m
    pj[L.PJ_G_JOINT] = p.gain_joint_Hz_per_rad_per_s
    pj[L.PJ_G_NOC_PI] = p.gain_noci_pi_Hz_per_Nm
    pj[L.PJ_G_NOC_0] = p.gain_noci_0_Hz_per_rad
    pj[L.PJ_G_CUT] = p.gain_cutaneous_Hz_per_N
    pj[L.PJ_RATE_MAX] = p.rate_max_hz

    tab = p._unit_table
    pmu = np.zeros((L.NPMU, p.n_mu), dtype=np.float64)
    pmu[L.PMU_MUSCLE] = tab["muscle"]
    pmu[L.PMU_TYPE] = tab["type"]
    pmu[L.PMU_TAU] = tab["tau_s"]
    pmu[L.PMU_QDECAY] = libm.exp(-p.dt_s / tab["tau_s"])        # seed (38)
    pmu[L.PMU_C0_NOM] = tab["c0_gf"]
    pmu[L.PMU_KMIN] = tab["k_min"]
    pmu[L.PMU_KSEC0] = tab["k_sec0_gf_per_cm"]
    pmu[L.PMU_A] = p.hill_a_gf
    pmu[L.PMU_B] = tab["b_cm_per_s"]
    pmu[L.PMU_L0] = tab["l0_cm"]
    pmu[L.PMU_ALPHA_S] = p.alpha_sec_per_cm
    pmu[L.PMU_DESENS_EPS] = tab["desens_eps"]
    pmu[L.PMU_COST] = tab["cost"]

    pm = np.zeros((2, L.NPM), dtype=np.float64)
    pm[:, L.PM_L0] = (p.l0_1_cm, p.l0_2_cm)
    pm[:, L.PM_KPEC0] = p.k_pec0_gf_per_cm
    pm[:, L.PM_ALPHA] = p.alpha_pec
    out = PlantArrays(np.ascontiguousarray(pj), np.ascontiguousarray(pmu),
                      np.ascontiguousarray(pm))
    for a in out:
        a.setflags(write=False)
    return out
