"""The plant against physics, the seed's limits, and itself (issue 2).

Figures the tests need are written here; nothing reads the seed.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plant import layout as L
from plant.geometry import geometry
from plant.muscle import force_length, motor_unit_update, sec_stiffness, tension_length
from plant.params import PlantParams
from plant.simulate import simulate, simulate_batch
from plant.step import plant_init, plant_step

P = PlantParams()
PJ, PMU, PM = P.kernel_arrays()


def fresh_state(theta0, omega0=0.0, params=P):
    pj, pmu, pm = params.kernel_arrays()
    js = np.zeros(L.NJS)
    ms = np.zeros((L.NMS, params.n_mu))
    mo = np.zeros((2, L.NMO))
    s = np.zeros(L.N_SENS)
    plant_init(pj, pmu, pm, theta0, omega0, js, ms, mo, s)
    return js, ms, mo, s


# ---------------------------------------------------------------- geometry

def test_muscle_lengths_match_law_of_cosines():
    L1, L2, L3 = P.L1_m, P.L2_m, P.L3_m
    for th in np.linspace(0.01, math.pi - 0.01, 50):
        _, _, _, _, l1, l2, dl1, dl2, _, _, _, _ = geometry(th, L1, L2, L3, P.rho1, P.rho3)
        # independent: l1^2 = L1^2 + L2^2 - 2 L1 L2 cos(theta), l2 with pi - theta
        c1 = math.sqrt(L1 ** 2 + L2 ** 2 - 2 * L1 * L2 * math.cos(th))
        c2 = math.sqrt(L3 ** 2 + L2 ** 2 + 2 * L3 * L2 * math.cos(th))
        assert l1 == pytest.approx(c1, rel=1e-12)
        assert l2 == pytest.approx(c2, rel=1e-12)
        assert dl1 == pytest.approx(L1 * L2 * math.sin(th) / c1, rel=1e-9)
        assert dl2 == pytest.approx(-L3 * L2 * math.sin(th) / c2, rel=1e-9)


def test_geometry_limits_at_zero_and_pi():
    L1, L2, L3 = P.L1_m, P.L2_m, P.L3_m
    _, _, _, _, l1, l2, dl1, dl2, _, _, _, _ = geometry(math.pi, L1, L2, L3, P.rho1, P.rho3)
    assert (l1, l2, dl1, dl2) == (L1 + L2, L2 - L3, 0.0, 0.0)
    _, _, _, _, l1, l2, dl1, dl2, _, _, _, _ = geometry(0.0, L1, L2, L3, P.rho1, P.rho3)
    assert (l1, l2, dl1, dl2) == (L2 - L1, L2 + L3, 0.0, 0.0)
    # the limits are the values approached from inside
    _, _, _, _, l1, l2, _, _, _, _, _, _ = geometry(math.pi - 1e-7, L1, L2, L3, P.rho1, P.rho3)
    assert l1 == pytest.approx(L1 + L2, rel=1e-9) and l2 == pytest.approx(L2 - L3, rel=1e-9)
    _, _, _, _, l1, l2, _, _, _, _, _, _ = geometry(1e-7, L1, L2, L3, P.rho1, P.rho3)
    assert l1 == pytest.approx(L2 - L1, rel=1e-9) and l2 == pytest.approx(L2 + L3, rel=1e-9)


def test_geometry_equals_the_literal_3a_3d():
    """The kernel's triangle form of (3a)-(3d) gives the seed's printed forms' numbers."""
    from plant.geometry import geometry_literal
    L1, L2, L3 = P.L1_m, P.L2_m, P.L3_m
    for th in np.linspace(1e-3, math.pi - 1e-3, 97):
        fast = geometry(th, L1, L2, L3, P.rho1, P.rho3)
        lit = geometry_literal(th, L1, L2, L3, P.rho1, P.rho3)
        for name, a, b in zip(("sphi", "cphi", "spsi", "cpsi", "l1", "l2", "dl1", "dl2",
                               "dphi", "dpsi", "sth", "cth"), fast, lit):
            assert a == pytest.approx(b, rel=1e-12, abs=1e-15), (name, th)
    # at the ends both give the seed's limits (sin of the angles within rounding)
    for th in (0.0, math.pi):
        fast = geometry(th, L1, L2, L3, P.rho1, P.rho3)
        lit = geometry_literal(th, L1, L2, L3, P.rho1, P.rho3)
        for a, b in zip(fast, lit):
            assert a == pytest.approx(b, rel=1e-12, abs=1e-15)


def test_angle_derivative_limits():
    # seed: lim_{theta->pi} dphi/dtheta = -(1 + rho1)/2, lim_{theta->0} = -(1 + 1/rho1)/2
    _, _, _, _, _, _, _, _, dphi, dpsi, _, _ = geometry(math.pi, P.L1_m, P.L2_m, P.L3_m, P.rho1, P.rho3)
    assert dphi == pytest.approx(-0.5 * (1 + P.rho1))
    assert dpsi == pytest.approx(0.5 * (1 + 1 / P.rho3))
    _, _, _, _, _, _, _, _, dphi, dpsi, _, _ = geometry(0.0, P.L1_m, P.L2_m, P.L3_m, P.rho1, P.rho3)
    assert dphi == pytest.approx(-0.5 * (1 + 1 / P.rho1))
    assert dpsi == pytest.approx(0.5 * (1 + P.rho3))


# ---------------------------------------------------------------- muscle laws

def test_force_length_segments_and_clamp():
    assert force_length(1.0) == (1.0, 0.0)
    assert force_length(0.9)[0] == pytest.approx(4 / 3 * 0.9 - 1 / 3.75)
    assert force_length(0.7)[0] == pytest.approx(4 * 0.7 - 2.4)
    assert force_length(1.2)[0] == pytest.approx(-10 / 7 * 1.2 + 2.5)
    # continuity at the joints
    for x in (0.8, 0.95, 1.05):
        assert force_length(x - 1e-12)[0] == pytest.approx(force_length(x + 1e-12)[0], abs=1e-9)
    # clamped at zero outside the positive range
    assert force_length(0.5) == (0.0, 0.0)
    assert force_length(2.0) == (0.0, 0.0)


def test_sec_stiffness_and_its_derivative():
    K0, a = 12.0, 1.0
    assert sec_stiffness(0.0, K0, a)[0] == K0
    for x in (1e-6, 1e-3, 0.1, 0.7):
        K, dK = sec_stiffness(x, K0, a)
        assert K == pytest.approx(K0 * math.expm1(a * x) / (a * x), rel=1e-12)
        h = 1e-7
        fd = (sec_stiffness(x + h, K0, a)[0] - sec_stiffness(x - h, K0, a)[0]) / (2 * h)
        assert dK == pytest.approx(fd, rel=1e-5)


def test_inactive_unit_carries_no_force():
    A, dA = tension_length(20.3, 20.0)
    T, dT, x1, x1dot, region, _ = motor_unit_update(
        20.3, A, dA, 0.0, 20.1, 0.3, 17.0, 1.0, 4.0, 4.0, 0.01, -1.0, 0.0)
    assert (T, dT, x1, x1dot, region) == (0.0, 0.0, 20.3, 0.0, L.REGION_INACTIVE)


def test_slack_unit_shortens_at_v_and_carries_no_force():
    qc, a, b = 3.0, 4.0, 4.0
    A, dA = tension_length(20.0, 20.0)
    T, _, x1, x1dot, region, _ = motor_unit_update(
        20.0, A, dA, qc, 20.05, 0.0, 17.0, 1.0, a, b, 0.01, -1.0, 0.0)
    v = b * qc * 1.0 / a
    assert region == L.REGION_SLACK and T == 0.0
    assert x1 == pytest.approx(20.0 - v * 0.01) and x1dot == pytest.approx(-v)


# ---------------------------------------------------------------- moment of inertia

def test_moment_of_inertia_is_parallel_axis_theorem():
    m, r = P.mass_kg, P.radius_m
    length = P.L1_m + P.L3_m + P.L4_m
    i_com = m / 12.0 * (3 * r ** 2 + length ** 2)
    l_com = (P.L1_m + P.L4_m - P.L3_m) / 2.0
    assert P.I_j_kgm2 == pytest.approx(i_com + m * l_com ** 2, rel=1e-12)
    assert PJ[L.PJ_IJ] == P.I_j_kgm2


# ---------------------------------------------------------------- whole-plant behaviour

def tetanus(muscle, n=150, theta0=math.pi / 2):
    pulses = np.zeros((n, P.n_mu), dtype=bool)
    pulses[:, P.mu_muscle == muscle] = True
    return simulate(P, pulses, theta0)


def test_tetanus_of_muscle_1_flexes_and_of_muscle_2_extends():
    # from near pi gravity is weak; muscle 1 pulls toward 0
    t1 = tetanus(0, theta0=2.5)
    assert t1.theta[-1] < 2.5 - 0.5
    assert t1.force[-1, 0] > 0.5 and t1.force[-1, 1] < t1.force[-1, 0]
    # from pi/2, muscle 2 (and gravity) push toward pi, faster than gravity alone
    t2 = tetanus(1, theta0=1.2)
    passive = simulate(P, np.zeros((150, P.n_mu), dtype=bool), 1.2)
    k = 15
    assert t2.theta[k] > passive.theta[k] > 1.2


def test_gravity_alone_pulls_toward_pi():
    tr = simulate(P, np.zeros((20, P.n_mu), dtype=bool), 1.0)
    assert np.all(np.diff(tr.theta) > 0)


def passive_energy(params, tr):
    """Kinetic + weight + PEC potential [J]; V_PEC = int T_PEC dl of (16)."""
    pj, pmu, pm = params.kernel_arrays()
    E = 0.5 * params.I_j_kgm2 * tr.omega ** 2 - params.mass_kg * params.g_m_per_s2 * params.L_com_m * np.cos(tr.theta)
    for m in range(2):
        l0, K, al = pm[m, L.PM_L0], pm[m, L.PM_KPEC0], pm[m, L.PM_ALPHA]
        dl = np.maximum(tr.length[:, m] * 100 - l0, 0.0)
        V_gf_cm = K * l0 / al * (l0 / al * np.expm1(al * dl / l0) - dl)
        E = E + params.force_multiplier * 9.807e-3 * V_gf_cm / 100.0
    return E


def test_passive_energy_drift_is_second_order():
    # Horizontal-plane limb (g = 0): only the conservative PECs act, in a well
    # between theta ~ 0.64 and 2.5 far from both spring zones.  With gravity the
    # passive limb always falls into the spring zone at pi (its equilibrium).
    drifts = []
    for dt in (0.01, 0.001):
        p = PlantParams.from_dict({**P.to_dict(), "dt_s": dt, "g_m_per_s2": 0.0, "B_s_Nms_per_rad": 0.0})
        n = int(round(10.0 / dt))
        tr = simulate(p, np.zeros((n, p.n_mu), dtype=bool), 2.5)
        assert not tr.limit.any()
        assert tr.theta.min() > p.chi_rad and tr.theta.max() < math.pi - p.chi_rad
        E = passive_energy(p, tr)
        drifts.append(np.max(np.abs(E - E[0])))
    assert drifts[0] < 1e-3 * passive_energy(p, tr)[0]
    assert drifts[0] / drifts[1] >= 50.0


def random_active_state(rng):
    js, ms, mo, s = fresh_state(rng.uniform(0.3, 2.9), rng.normal(0.0, 1.0))
    rate = rng.uniform(0.1, 0.9)
    for _ in range(int(rng.integers(1, 60))):
        plant_step(PJ, PMU, PM, js, ms, mo, s, (rng.random(P.n_mu) < rate).astype(np.uint8), 0.0)
    return js, ms, mo, s, (rng.random(P.n_mu) < rate).astype(np.uint8)


def test_analytic_dprime_matches_finite_difference():
    pj_fd = PJ.copy()
    pj_fd[L.PJ_DPRIME_FD] = 1.0
    rng = np.random.default_rng(7)
    n_active = 0
    for _ in range(150):
        js, ms, mo, s, pulses = random_active_state(rng)
        a = [x.copy() for x in (js, ms, mo, s)]
        b = [x.copy() for x in (js, ms, mo, s)]
        plant_step(PJ, PMU, PM, *a, pulses, 0.0)
        plant_step(pj_fd, PMU, PM, *b, pulses, 0.0)
        n_active += int(np.any(a[1][L.MS_REGION] == L.REGION_HILL))
        assert a[0][L.JS_DPRIME] == pytest.approx(b[0][L.JS_DPRIME], rel=1e-4)
        # the FD D' changes only D', so the step is otherwise the same
        assert np.array_equal(a[1], b[1])
    assert n_active > 100


def test_muscle_force_derivative_matches_finite_difference():
    # dF/dl (48) from the chain rule against a difference of T_SEC with branches held
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(200):
        js, ms, mo, s, pulses = random_active_state(rng)
        for u in range(P.n_mu):
            if ms[L.MS_QC, u] <= 0.0:
                continue
            l = ms[L.MS_X1, u] + rng.uniform(0.0, 0.2)
            l0 = PMU[L.PMU_L0, u]
            args = (ms[L.MS_QC, u], ms[L.MS_X1, u], ms[L.MS_X1DOT, u], PMU[L.PMU_KSEC0, u],
                    PMU[L.PMU_ALPHA_S, u], PMU[L.PMU_A, u], PMU[L.PMU_B, u], P.dt_s)
            T, dT, _, _, region, cap = motor_unit_update(l, *tension_length(l, l0), *args, -1.0, 0.0)
            h = 1e-6
            Tp = motor_unit_update(l + h, *tension_length(l + h, l0), *args, region, cap)[0]
            Tn = motor_unit_update(l - h, *tension_length(l - h, l0), *args, region, cap)[0]
            assert dT == pytest.approx((Tp - Tn) / (2 * h), rel=1e-4, abs=1e-6)
            checked += 1
    assert checked > 500


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), rate=st.floats(0.0, 1.0), theta0=st.floats(0.05, math.pi - 0.05),
       omega0=st.floats(-5.0, 5.0))
def test_random_pulse_trains_stay_finite_and_inactive_units_carry_nothing(seed, rate, theta0, omega0):
    rng = np.random.default_rng(seed)
    pulses = rng.random((300, P.n_mu)) < rate
    pulses[:, rng.integers(0, P.n_mu)] = False  # one unit never fires
    tr = simulate(P, pulses, theta0, omega0)
    for name in ("theta", "omega", "length", "velocity", "force", "c0", "q_c", "x1", "t_sec", "sensory"):
        assert np.all(np.isfinite(getattr(tr, name))), name
    assert np.all((tr.theta >= 0.0) & (tr.theta <= math.pi))
    assert np.all(tr.sensory >= 0.0)
    never = ~pulses.any(axis=0)
    assert np.all(tr.t_sec[:, never] == 0.0)
    assert np.all(tr.q_c[:, never] == 0.0)


# ---------------------------------------------------------------- desensitization

def volley(n_on, n_total=400, unit=0):
    pulses = np.zeros((n_total, P.n_mu), dtype=bool)
    pulses[:n_on, unit] = True
    return simulate(P, pulses, math.pi / 2)


def test_short_volley_leaves_c0_nominal():
    tr = volley(P.desens_volley_aps - 2)
    assert np.all(tr.c0[:, 0] == PMU[L.PMU_C0_NOM, 0])


def test_long_volley_lowers_c0_then_it_recovers():
    n_on = 150  # 1.5 s at 100 APs/s
    tr = volley(n_on, n_total=1000)
    c0_nom = PMU[L.PMU_C0_NOM, 0]
    c0 = tr.c0[:, 0]
    # nominal until the decimated block has seen a volley longer than threshold
    first = np.argmax(c0 < c0_nom)
    assert P.desens_volley_aps <= first <= P.desens_volley_aps + 11
    assert c0[n_on] < 0.6 * c0_nom
    # recovers over the following seconds, monotonically, toward nominal
    after = c0[n_on + 10:]
    assert np.all(np.diff(after) >= 0.0)
    assert after[-1] > 0.9 * c0_nom
    # the other units were not touched
    assert np.all(tr.c0[:, 1:] == PMU[L.PMU_C0_NOM, 1:])


# ---------------------------------------------------------------- external torque and obstacle

def test_external_torque_pushes_the_limb():
    n = 30
    push = np.full(n, 0.05)
    a = simulate(P, np.zeros((n, P.n_mu), dtype=bool), 1.0, ext_torque=push)
    b = simulate(P, np.zeros((n, P.n_mu), dtype=bool), 1.0, ext_torque=-push)
    assert a.theta[-1] > b.theta[-1]


def test_obstacle_gives_contact_force_and_cutaneous_drive():
    p = PlantParams.from_dict({**P.to_dict(), "obstacle_enabled": True, "obstacle_angle_rad": 1.8,
                               "obstacle_dir": 1})
    tr = simulate(p, np.zeros((100, p.n_mu), dtype=bool), 1.2)
    touching = tr.contact_force > 0
    assert touching.any()
    assert tr.theta.max() < 1.8 + 0.3  # the object holds the limb back
    cut = tr.afferent("cutaneous")
    assert np.all((cut > 0) == touching)
    free = simulate(P, np.zeros((100, P.n_mu), dtype=bool), 1.2)
    assert np.all(free.contact_force == 0) and free.theta.max() > 2.5


def test_nociceptor_near_pi_fires_in_the_spring_zone():
    tr = simulate(P, np.zeros((200, P.n_mu), dtype=bool), 2.0)
    in_zone = tr.theta > math.pi - P.chi_rad
    assert in_zone.any()
    noc = tr.afferent("noci_pi")
    assert np.all(noc[~in_zone] == 0.0) and noc[in_zone].max() > 0


# ---------------------------------------------------------------- batch and builds

def random_batch(n_pop=6, n_steps=120, seed=0):
    rng = np.random.default_rng(seed)
    pulses = rng.random((n_pop, n_steps, P.n_mu)) < rng.uniform(0.05, 0.8, size=(n_pop, 1, 1))
    theta0 = rng.uniform(0.3, 2.8, n_pop)
    omega0 = rng.normal(0.0, 1.0, n_pop)
    ext = rng.normal(0.0, 0.01, (n_pop, n_steps))
    return pulses, theta0, omega0, ext


FIELDS = ("theta", "omega", "length", "velocity", "force", "c0", "q_c", "x1", "t_sec",
          "region", "sensory", "limit", "contact_force")


def test_batch_equals_individual_calls_bit_for_bit():
    pulses, theta0, omega0, ext = random_batch()
    batch = simulate_batch(P, pulses, theta0, omega0, ext)
    for i in range(len(theta0)):
        one = simulate(P, pulses[i], theta0[i], omega0[i], ext[i])
        for f in FIELDS:
            assert np.array_equal(getattr(batch, f)[i], getattr(one, f)), f


def test_parallel_and_serial_builds_agree_bit_for_bit():
    pulses, theta0, omega0, ext = random_batch(n_pop=8, seed=1)
    par = simulate_batch(P, pulses, theta0, omega0, ext, parallel=True)
    ser = simulate_batch(P, pulses, theta0, omega0, ext, parallel=False)
    for f in FIELDS:
        assert np.array_equal(getattr(par, f), getattr(ser, f)), f


def test_force_is_converted_from_gram_force_once():
    tr = tetanus(0, n=40)
    # F = f * 9.807e-3 N/gf * (sum T_SEC + T_PEC); below l0 the PEC is zero
    below = tr.length[:, 0] * 100 < P.l0_1_cm
    step_forces = P.force_multiplier * 9.807e-3 * tr.t_sec[:, P.mu_muscle == 0].sum(axis=1)
    assert below.any()
    # tr.length is at the step's end; the force used l at its start (the previous row)
    prev_below = np.r_[False, below[:-1]]  # row 0 started at pi/2, where l1 > l0
    np.testing.assert_allclose(tr.force[prev_below, 0], step_forces[prev_below], rtol=1e-12)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="pulses"):
        simulate(P, np.zeros((10, P.n_mu + 1), dtype=bool), 1.0)
    with pytest.raises(ValueError, match="theta0"):
        simulate(P, np.zeros((10, P.n_mu), dtype=bool), 4.0)
    with pytest.raises(ValueError, match="ext_torque"):
        simulate_batch(P, np.zeros((2, 10, P.n_mu), dtype=bool), 1.0, ext_torque=np.zeros(3))


def test_a_blown_up_step_is_not_hidden_by_the_range_limit():
    js, ms, mo, s = fresh_state(1.0)
    plant_step(PJ, PMU, PM, js, ms, mo, s, np.zeros(P.n_mu, np.uint8), np.inf)
    assert not (math.isfinite(js[L.JS_THETA]) and math.isfinite(js[L.JS_OMEGA]))
    assert js[L.JS_LIMIT] == 0.0


def test_length_derivatives_equal_47c_47d_and_stay_accurate_at_the_ends():
    from plant.geometry import angle_derivatives, interior_angles, length_derivatives_literal
    L1, L2, L3 = P.L1_m, P.L2_m, P.L3_m
    for th in np.linspace(0.05, math.pi - 0.05, 40):
        sphi, cphi, spsi, cpsi, l1, l2, dl1, dl2, dphi, dpsi, _, _ = geometry(th, L1, L2, L3, P.rho1, P.rho3)
        lit = length_derivatives_literal(th, L2, sphi, cphi, spsi, cpsi, dphi, dpsi)
        assert dl1 == pytest.approx(lit[0], rel=1e-10) and dl2 == pytest.approx(lit[1], rel=1e-10)
    # within 1e-8 rad of the ends the literal forms are 0/0; ours match the
    # closed form of the law of cosines there
    for th in (1e-8, 1e-6, math.pi - 1e-6, math.pi - 1e-8):
        _, _, _, _, l1, l2, dl1, dl2, _, _, _, _ = geometry(th, L1, L2, L3, P.rho1, P.rho3)
        c1 = math.sqrt(L1 ** 2 + L2 ** 2 - 2 * L1 * L2 * math.cos(th))
        c2 = math.sqrt(L3 ** 2 + L2 ** 2 + 2 * L3 * L2 * math.cos(th))
        assert dl1 == pytest.approx(L1 * L2 * math.sin(th) / c1, rel=1e-6)
        assert dl2 == pytest.approx(-L3 * L2 * math.sin(th) / c2, rel=1e-6)
        assert abs(dl1) <= L1 * L2 / (L2 - L1) and abs(dl2) <= L3 * L2 / (L2 - L3)


@pytest.mark.parametrize("mix", [(5, 2, 1), (25, 10, 5), (1, 1, 0)])
def test_vectorised_unit_loop_equals_the_scalar_law_bit_for_bit(mix):
    """plant_step's unit loop (SIMD for enough units, scalar below) gives, unit
    by unit, exactly what motor_unit_update called on its own gives."""
    params = PlantParams.from_dict({f"mix_{m}_{t}": k for m in (1, 2)
                                    for t, k in zip(("S", "FR", "FF"), mix)})
    pj, pmu, pm = params.kernel_arrays()
    rng = np.random.default_rng(11)
    js, ms, mo, s = fresh_state(1.4, params=params)
    n_mu = params.n_mu
    seen = set()
    for step in range(300):
        pulses = (rng.random(n_mu) < 0.4).astype(np.uint8)
        before = ms.copy()
        l1, l2 = js[L.JS_L1] * 100.0, js[L.JS_L2] * 100.0
        plant_step(pj, pmu, pm, js, ms, mo, s, pulses, 0.0)
        for u in range(n_mu):
            l = l1 if pmu[L.PMU_MUSCLE, u] == 0.0 else l2
            A, dA = tension_length(l, pm[int(pmu[L.PMU_MUSCLE, u]), L.PM_L0])
            T, dT, x1, x1dot, region, _ = motor_unit_update(
                l, A, dA, ms[L.MS_QC, u], before[L.MS_X1, u], before[L.MS_X1DOT, u],
                pmu[L.PMU_KSEC0, u], pmu[L.PMU_ALPHA_S, u], pmu[L.PMU_A, u], pmu[L.PMU_B, u],
                P.dt_s, -1.0, 0.0)
            assert (T, dT, x1, x1dot, region) == (
                ms[L.MS_TSEC, u], ms[L.MS_DTSEC, u], ms[L.MS_X1, u], ms[L.MS_X1DOT, u],
                ms[L.MS_REGION, u]), (step, u)
            seen.add(region)
    # every branch was exercised: inactive, Hill, fast, stretch, slack
    assert seen == {L.REGION_INACTIVE, L.REGION_HILL, L.REGION_FAST, L.REGION_STRETCH, L.REGION_SLACK}, seen
