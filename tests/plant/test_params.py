"""Tests of plant/params.py: the seed's worked numbers, derived values, the
dict round trip, every refusal, and the kernel arrays of plant/layout.py.

The seed figures below are copied from the seed (and the table of
``shared/docs/seed-notes.md``); the tests never read the seed file.
Tolerance: 0.5 % relative (the seed rounds k_min before dividing), written at
each assertion.
"""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from plant import layout as L
from plant.params import (
    GF_TO_N, PlantArrays, PlantParams, PlantParamsError, c0_for, fibres_per_unit,
    k_min_for, k_pec0, k_sec0, l_com, moment_of_inertia, round_half_up, v_max_for,
)

REL = 0.005  # 0.5 %, the acceptance tolerance for the seed's printed numbers


# ---- the seed's worked numbers -------------------------------------------------------

def test_100_s_fibres():
    k = k_min_for(100, "S")
    assert k == pytest.approx(8.81, rel=REL)                   # seed after (24b)
    assert c0_for(k) == pytest.approx(0.454, rel=REL)          # 0.454 g
    assert v_max_for(k, 0.2) == pytest.approx(0.0227, rel=REL)  # l0/s (printed 0.023)
    assert v_max_for(k, 0.2 * 20.0) == pytest.approx(0.454, rel=REL)  # cm/s at l0 = 20 cm
    assert c0_for(k) * GF_TO_N == pytest.approx(4.45e-3, rel=REL)  # N (seed-notes item 13)


def test_100_ff_fibres():
    k = k_min_for(100, "FF")
    assert k == pytest.approx(0.288, rel=REL)
    assert c0_for(k) == pytest.approx(13.9, rel=REL)
    assert v_max_for(k, 0.2) == pytest.approx(0.694, rel=REL)
    assert v_max_for(k, 0.2 * 20.0) == pytest.approx(13.9, rel=REL)


def test_fibres_per_unit_seed_mix():
    # 5 S + 2 FR + 1 FF at k_w = 0.25: (26) gives 168.6 -> 169 (rounded up);
    # (25): 0.46*169 = 77.74 -> 78, 0.26*169 = 43.94 -> 44 (nearest).
    assert fibres_per_unit((5, 2, 1), 0.25) == (169, 78, 44)
    # floor would give 77 and 43, so the rounding is pinned down here
    assert math.floor(0.46 * 169) == 77 and math.floor(0.26 * 169) == 43


def test_round_half_up():
    assert round_half_up(2.5) == 3 and round_half_up(3.5) == 4 and round_half_up(2.49) == 2


@pytest.mark.parametrize("n, t, kmin, c0", [
    (169, "S", 5.21, 0.767), (78, "FR", 1.31, 3.05), (44, "FF", 0.655, 6.11)])
def test_k_min_c0_seed_mix(n, t, kmin, c0):
    k = k_min_for(n, t)
    assert k == pytest.approx(kmin, rel=REL)
    assert c0_for(k) == pytest.approx(c0, rel=REL)


def test_whole_muscle_max_force():
    p = PlantParams()
    # seed: 16 g (0.157 N), "a/k_w"; the rounded fibre counts give 16.07 g (0.43 %)
    for f in p.max_force_gf:
        assert f == pytest.approx(16.0, rel=REL)
        assert f == pytest.approx(p.hill_a_gf / p.k_w, rel=REL)
    assert 16.0 * GF_TO_N == pytest.approx(0.157, rel=REL)


@pytest.mark.parametrize("n, t, tau_b, expected", [
    (169, "S", 0.150, 6.74), (78, "FR", 0.085, 12.32), (44, "FF", 0.064, 17.12)])
def test_k_sec0_seed(n, t, tau_b, expected):
    k = k_min_for(n, t)
    assert k_sec0(k, c0_for(k), 0.2 * 20.0, tau_b) == pytest.approx(expected, rel=REL)


def test_k_pec0_seed():
    # seed prints 0.04 (one significant figure); exact is 0.03984
    v = k_pec0(12.0, 8.3, 0.25, 20.0)
    assert v == pytest.approx(0.04, rel=REL)
    assert v == pytest.approx(12 * 8.3 * 2e-3 / 0.25 / 20.0, rel=1e-12)


def test_defaults_carry_the_seed_numbers():
    p = PlantParams()
    assert p.fibres(1) == p.fibres(2) == (169, 78, 44)
    idx = [0, 5, 7]  # first S, FR, FF of muscle 1
    np.testing.assert_allclose(p.mu_k_min[idx], [5.21, 1.31, 0.655], rtol=REL)
    np.testing.assert_allclose(p.mu_c0_gf[idx], [0.767, 3.05, 6.11], rtol=REL)
    np.testing.assert_allclose(p.mu_k_sec0_gf_per_cm[idx], [6.74, 12.32, 17.12], rtol=REL)
    np.testing.assert_allclose(p.k_pec0_gf_per_cm, [0.04, 0.04], rtol=REL)
    assert np.all(p.mu_k_min > 0.1)


# ---- mechanics-derived values -------------------------------------------------------

def test_moment_of_inertia_parallel_axis():
    p = PlantParams()
    m, r, L1, L3, L4 = p.mass_kg, p.radius_m, p.L1_m, p.L3_m, p.L4_m
    i_com = m / 12.0 * (3 * r**2 + (L1 + L3 + L4) ** 2)   # seed text before (6)
    lc = (L1 + L4 - L3) / 2.0
    assert p.L_com_m == pytest.approx(lc, rel=1e-15)
    assert p.I_j_kgm2 == pytest.approx(i_com + m * lc**2, rel=1e-12)
    # and for an asymmetric limb, where the seed's (6) is wrong
    args = (0.5, 0.03, 0.07, 0.4, 0.02)
    m, L1, L3, L4, r = args
    lc = l_com(L1, L3, L4)
    i_ref = m / 12.0 * (3 * r**2 + (L1 + L3 + L4) ** 2) + m * lc**2
    assert moment_of_inertia(*args) == pytest.approx(i_ref, rel=1e-12)
    seed6 = m * (((L1 + L3) ** 2 + L4**2 - L4 * (L1 + L3)) / 3 + r**2 / 4)
    assert abs(seed6 - i_ref) / i_ref > 0.01


def test_gf_to_newton():
    assert GF_TO_N == 9.807e-3
    assert 1000.0 * GF_TO_N == pytest.approx(9.807, rel=1e-12)   # 1 kgf = g N
    assert PlantParams().kernel_arrays().pj[L.PJ_GF_TO_N] == 9.807e-3


def test_torque_ratio_and_damping_budget():
    p = PlantParams()
    ratio = p.peak_muscle_torque_Nm[0] / p.peak_weight_torque_Nm
    assert 2.0 < ratio < 10.0          # several times, not hundreds (seed-notes item 19)
    assert p.B_s_Nms_per_rad * p.dt_s / p.I_j_kgm2 <= 0.2   # seed-notes item 19
    assert p.K_s_Nm_per_rad * p.chi_rad > p.peak_weight_torque_Nm


def test_rho_and_desens():
    p = PlantParams()
    assert p.rho1 == pytest.approx(0.175 / 0.225)
    assert p.rho3 == pytest.approx(0.175 / 0.225)
    assert p.desens_eps == 2.0 ** -19
    # after n consecutive pulses y = 2(1 - 2^-n) of (39) equals 2 - eps (seed-notes item 1)
    n = p.desens_volley_aps
    y = 0.0
    for _ in range(n):
        y = 1.0 + 0.5 * y
    assert y == pytest.approx(2.0 - p.desens_eps, abs=1e-15)


def test_unit_order():
    p = PlantParams(mix_1_S=2, mix_1_FR=1, mix_1_FF=0, mix_2_S=1, mix_2_FR=0, mix_2_FF=3)
    assert p.n_mu == 7
    assert p.mu_muscle.tolist() == [0, 0, 0, 1, 1, 1, 1]
    assert p.mu_type.tolist() == [0, 0, 1, 0, 2, 2, 2]
    assert p.mu_muscle.dtype.kind == "i" and p.mu_type.dtype.kind == "i"


# ---- round trip ---------------------------------------------------------------------

def test_round_trip_exact():
    p = PlantParams()
    d = p.to_dict()
    assert PlantParams.from_dict(d) == p
    s = json.dumps(d)
    assert PlantParams.from_dict(json.loads(s)) == p
    assert json.loads(s) == d


def test_round_trip_awkward_floats():
    p = PlantParams(dt_s=0.1 / 3, mass_kg=0.1 + 0.2, obstacle_arm_m=0.3 - 1e-9,
                    dprime="finite_difference", obstacle_dir=-1, stop_at_zero=False)
    q = PlantParams.from_dict(json.loads(json.dumps(p.to_dict())))
    assert q == p and hash(q) == hash(p)
    assert q.dt_s == 0.1 / 3 and q.mass_kg == 0.1 + 0.2


def test_hashable_comparable_frozen():
    p, q = PlantParams(), PlantParams()
    assert p == q and hash(p) == hash(q) and len({p, q}) == 1
    assert PlantParams(mass_kg=0.031) != p
    with pytest.raises(Exception):
        p.mass_kg = 1.0  # frozen
    p.kernel_arrays()  # caching must not change equality
    assert p == q and hash(p) == hash(q)


def test_int_accepted_for_float_field():
    p = PlantParams.from_dict({"g_m_per_s2": 10, "l0_1_cm": 20})
    assert isinstance(p.g_m_per_s2, float) and p.g_m_per_s2 == 10.0
    assert p == PlantParams(g_m_per_s2=10.0)


@settings(max_examples=40, deadline=None)
@given(mix=st.lists(st.integers(0, 12), min_size=6, max_size=6),
       k_w=st.floats(0.12, 0.5))
def test_any_accepted_mix_is_consistent(mix, k_w):
    keys = ["mix_1_S", "mix_1_FR", "mix_1_FF", "mix_2_S", "mix_2_FR", "mix_2_FF"]
    d = dict(zip(keys, mix), k_w=k_w)
    try:
        p = PlantParams.from_dict(d)
    except PlantParamsError as e:
        assert "\n" not in str(e) and re.search(r"'(mix_[12]_[SFR]+|k_w)'", str(e))
        return
    assert p.n_mu == sum(mix)
    assert np.all(p.mu_k_min > 0.1)
    arr = p.kernel_arrays()
    assert all(np.all(np.isfinite(a)) for a in arr)
    # every unit's C0 is below the whole muscle's a/k_w, and (26) keeps the sum at
    # a/k_w up to the fibre-count rounding (ceil makes it slightly smaller or equal)
    for m in (0, 1):
        tot = p.mu_c0_gf[p.mu_muscle == m].sum()
        if tot > 0:
            assert tot <= p.hill_a_gf / k_w * (1 + 1e-9) + 2.0 * p.mu_c0_gf.max()
    assert PlantParams.from_dict(json.loads(json.dumps(p.to_dict()))) == p


# ---- refusals -----------------------------------------------------------------------

BAD = [
    ({"mass_kg": -1.0}, "mass_kg"),
    ({"mass_kg": 0}, "mass_kg"),
    ({"mass_kg": "heavy"}, "mass_kg"),
    ({"mass_kg": True}, "mass_kg"),
    ({"mass_kg": float("nan")}, "mass_kg"),
    ({"mass_kg": None}, "mass_kg"),
    ({"radius_m": -0.01}, "radius_m"),
    ({"L1_m": 0.0}, "L1_m"),
    ({"L4_m": -0.2}, "L4_m"),
    ({"L1_m": 0.2}, "L1_m"),              # L1 >= L2
    ({"L3_m": 0.25}, "L3_m"),             # L3 >= L2
    ({"L2_m": 0.0}, "L2_m"),
    ({"dt_s": 0.0}, "dt_s"),
    ({"dt_s": -0.01}, "dt_s"),
    ({"dt_s": 1.0}, "dt_s"),
    ({"tau_S_ms": 0.0}, "tau_S_ms"),
    ({"tau_FF_ms": -10}, "tau_FF_ms"),
    ({"tau_B_FR_ms": 0}, "tau_B_FR_ms"),
    ({"l0_1_cm": 25.0}, "l0_1_cm"),       # muscle 1 spans [17.5, 22.5] cm
    ({"l0_2_cm": 17.0}, "l0_2_cm"),
    ({"L3_m": 0.001, "l0_2_cm": 20.2}, "l0_2_cm"),
    ({"l0_1_cm": 0.0}, "l0_1_cm"),
    ({"mix_1_S": -1}, "mix_1_S"),
    ({"mix_1_S": 2.5}, "mix_1_S"),
    ({"mix_1_FR": "2"}, "mix_1_FR"),
    ({"mix_2_FF": True}, "mix_2_FF"),
    ({"mix_2_S": 0, "mix_2_FR": 0, "mix_2_FF": 0}, "mix_2_S"),
    ({"mix_1_S": 0, "mix_1_FR": 0, "mix_1_FF": 3000}, "mix_1_FF"),  # 0 fibres per unit
    ({"k_w": 0.0}, "k_w"),
    ({"k_w": 1.5}, "k_w"),
    ({"k_w": 0.02}, "k_w"),               # derived: FF units get k_min ~ 0.05 <= 0.1
    ({"chi_rad": 0.0}, "chi_rad"),
    ({"chi_rad": 1.0}, "chi_rad"),
    ({"force_multiplier": 0}, "force_multiplier"),
    ({"hill_a_gf": -4.0}, "hill_a_gf"),
    ({"hill_b_per_l0": 0.0}, "hill_b_per_l0"),
    ({"alpha_pec": 0.0}, "alpha_pec"),
    ({"beta_pec_gf_per_cm2": -8.3}, "beta_pec_gf_per_cm2"),
    ({"alpha_sec_per_cm": 0.0}, "alpha_sec_per_cm"),
    ({"K_s_Nm_per_rad": -1.0}, "K_s_Nm_per_rad"),
    ({"B_s_Nms_per_rad": 1.0}, "B_s_Nms_per_rad"),   # B dt / I_j = 12
    ({"obstacle_damping_Nms_per_rad": 1.0}, "obstacle_damping_Nms_per_rad"),
    ({"obstacle_dir": 0}, "obstacle_dir"),
    ({"obstacle_dir": 1.0}, "obstacle_dir"),
    ({"obstacle_angle_rad": 4.0}, "obstacle_angle_rad"),
    ({"obstacle_arm_m": 1.0}, "obstacle_arm_m"),
    ({"obstacle_arm_m": 0.0}, "obstacle_arm_m"),
    ({"obstacle_stiffness_Nm_per_rad": -5.0}, "obstacle_stiffness_Nm_per_rad"),
    ({"stop_at_zero": 1}, "stop_at_zero"),
    ({"obstacle_enabled": "yes"}, "obstacle_enabled"),
    ({"dprime": "central"}, "dprime"),
    ({"desens_volley_aps": 0}, "desens_volley_aps"),
    ({"desens_volley_aps": 20.0}, "desens_volley_aps"),
    ({"fd_h_rad": 0.0}, "fd_h_rad"),
    ({"rate_max_hz": 0}, "rate_max_hz"),
    ({"gain_Ib_Hz_per_N": -1.0}, "gain_Ib_Hz_per_N"),
    ({"g_m_per_s2": -9.807}, "g_m_per_s2"),
    ({"nonsense_key": 1}, "nonsense_key"),
]


@pytest.mark.parametrize("bad, key", BAD, ids=[k + ":" + repr(v) for v, k in BAD])
def test_refusals_name_the_key(bad, key):
    with pytest.raises(PlantParamsError) as ei:
        PlantParams.from_dict(bad)
    msg = str(ei.value)
    assert "\n" not in msg
    assert msg.startswith(f"plant parameter '{key}'"), msg
    assert isinstance(ei.value, ValueError)


def test_refusal_message_format():
    with pytest.raises(PlantParamsError, match=r"^plant parameter 'mass_kg': must be > 0, got -1\.0$"):
        PlantParams(mass_kg=-1.0)


def test_direct_construction_is_validated_too():
    with pytest.raises(PlantParamsError, match="'l0_1_cm'"):
        PlantParams(l0_1_cm=30.0)


def test_from_dict_needs_a_mapping():
    with pytest.raises(PlantParamsError, match="mapping"):
        PlantParams.from_dict([("mass_kg", 1.0)])


# ---- kernel arrays ------------------------------------------------------------------

def test_kernel_arrays_layout():
    p = PlantParams()
    a = p.kernel_arrays()
    assert isinstance(a, PlantArrays)
    assert a.pj.shape == (L.NPJ,) and a.pmu.shape == (L.NPMU, p.n_mu) and a.pm.shape == (2, L.NPM)
    for x in a:
        assert x.dtype == np.float64 and x.flags.c_contiguous and x.flags.writeable
        assert np.all(np.isfinite(x))
    pj, pmu, pm = a
    assert pj[L.PJ_DT] == 0.010 and pj[L.PJ_L1] == 0.025 and pj[L.PJ_L4] == 0.275
    assert pj[L.PJ_IJ] == p.I_j_kgm2 and pj[L.PJ_LCOM] == 0.1375
    assert pj[L.PJ_DESENS_EPS] == 2.0 ** -19
    assert pj[L.PJ_DPRIME_FD] == 0.0 and pj[L.PJ_FD_H] == 1e-6
    assert pj[L.PJ_STOP0] == 1.0 and pj[L.PJ_OBS_ON] == 0.0
    assert pj[L.PJ_OBS_ARM] == pytest.approx(0.3) and pj[L.PJ_OBS_DIR] == 1.0
    assert pj[L.PJ_RATE_MAX] == 200.0 and pj[L.PJ_FMULT] == 40.0
    assert pj[L.PJ_RHO1] == pytest.approx(p.rho1)
    assert pmu[L.PMU_MUSCLE].tolist() == p.mu_muscle.tolist()
    assert pmu[L.PMU_TYPE].tolist() == p.mu_type.tolist()
    # unit 0 is an S unit of muscle 1, unit 7 its FF unit, unit 8 muscle 2's first S
    assert pmu[L.PMU_TAU, 0] == 0.035 and pmu[L.PMU_TAU, 7] == 0.010
    assert pmu[L.PMU_QDECAY, 0] == pytest.approx(math.exp(-0.010 / 0.035), rel=1e-15)
    assert pmu[L.PMU_QDECAY, 7] == pytest.approx(math.exp(-1.0), rel=1e-15)
    assert pmu[L.PMU_C0_NOM, 0] == pytest.approx(0.767, rel=REL)
    assert pmu[L.PMU_KSEC0, 7] == pytest.approx(17.12, rel=REL)
    assert pmu[L.PMU_KMIN, 5] == pytest.approx(1.31, rel=REL)
    assert pmu[L.PMU_MUSCLE, 8] == 1.0 and pmu[L.PMU_TYPE, 8] == 0.0
    assert np.all(pmu[L.PMU_A] == 4.0) and np.all(pmu[L.PMU_B] == 4.0)  # 0.2 * 20 cm/s
    assert np.all(pmu[L.PMU_L0] == 20.0) and np.all(pmu[L.PMU_ALPHA_S] == 1.0)
    np.testing.assert_allclose(pmu[L.PMU_C0_NOM] * pmu[L.PMU_KMIN] / 4.0,
                               np.ones(p.n_mu), rtol=1e-15)  # C0 = a/k_min (24b)
    assert pm[0, L.PM_L0] == 20.0 and pm[1, L.PM_ALPHA] == 12.0
    assert pm[0, L.PM_KPEC0] == pytest.approx(0.03984, rel=1e-12)


def test_kernel_arrays_switches():
    p = PlantParams(dprime="finite_difference", stop_at_zero=False, obstacle_enabled=True,
                    obstacle_dir=-1, obstacle_arm_m=0.2, l0_2_cm=21.0, dt_s=0.001)
    pj, pmu, pm = p.kernel_arrays()
    assert pj[L.PJ_DPRIME_FD] == 1.0 and pj[L.PJ_STOP0] == 0.0 and pj[L.PJ_OBS_ON] == 1.0
    assert pj[L.PJ_OBS_DIR] == -1.0 and pj[L.PJ_OBS_ARM] == 0.2
    assert pm[1, L.PM_L0] == 21.0 and np.all(pmu[L.PMU_L0, 8:] == 21.0)
    assert np.all(pmu[L.PMU_B, 8:] == pytest.approx(0.2 * 21.0))
    assert pmu[L.PMU_QDECAY, 0] == pytest.approx(math.exp(-0.001 / 0.035), rel=1e-15)


def test_kernel_arrays_cached_and_copied():
    p = PlantParams()
    a, b = p.kernel_arrays(), p.kernel_arrays()
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
        assert x is not y
    a.pj[L.PJ_DT] = 99.0   # a caller's copy; the cache is untouched
    assert p.kernel_arrays().pj[L.PJ_DT] == 0.010
    # equal parameter sets give identical bits
    c = PlantParams.from_dict(p.to_dict()).kernel_arrays()
    for x, y in zip(b, c):
        assert x.tobytes() == y.tobytes()


# ---- the parameter document ---------------------------------------------------------

def test_docs_list_every_parameter():
    doc = Path(__file__).resolve().parents[2] / "docs" / "parameters.md"
    text = doc.read_text()
    rows = dict(re.findall(r"^\| `(\w+)` \| ([^|]+?) \|", text, flags=re.M))
    docs = PlantParams.field_docs()
    assert len(docs) == len(PlantParams().to_dict())
    for key, default, unit, reason in docs:
        assert key in rows, f"{key} missing from docs/parameters.md"
        assert reason and unit, key
        if isinstance(default, bool):
            assert rows[key] == str(default).lower(), key
        elif isinstance(default, str):
            assert rows[key] == f'"{default}"', key
        elif default is None:
            assert rows[key].startswith("null"), key
        else:
            assert float(rows[key]) == default, f"{key}: doc says {rows[key]}, code {default}"
