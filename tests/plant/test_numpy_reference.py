"""The NumPy reference plant (``benchmarks/numpy_plant.py``) against the numba kernel.

Two independent codings of the same scheme (seed (3)-(55) with the
resolutions of ``shared/docs/seed-notes.md``) must agree on random pulse
trains.  They cannot agree bit for bit: NumPy's sin/cos/tan/atan/exp/sinh
and its summation order differ from numba's by an ulp here and there.  The
acceptance tolerance is therefore relative, ``RTOL = 1e-9``:

- ``theta``: elementwise, ``|d| <= RTOL |theta| + 1e-12 rad``;
- every other float channel: ``|d| <= RTOL (|x| + max|x|)``, the max taken
  over the channel's whole record, because quantities that pass through zero
  (a tendon going slack, T_SEC = K (l - x1) with x1 -> l) carry the absolute
  rounding error of their parts;
- the discrete records (branch taken per unit, hard-limit flag) and C0 / Q_C
  (pure products, no transcendental functions) must be identical.

Measured on this machine (fixed seeds below): theta within ~2e-14 relative,
forces and sensory drives within ~1e-11 of their scale.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from plant import PlantParams, simulate_batch
from plant import layout as L

# benchmarks/ is not a package (and holds a script named plant.py): load the
# reference by path rather than putting that folder on sys.path.
_spec = importlib.util.spec_from_file_location(
    "numpy_plant", Path(__file__).resolve().parents[2] / "benchmarks" / "numpy_plant.py")
_np_plant = importlib.util.module_from_spec(_spec)
sys.modules.setdefault(_spec.name, _np_plant)  # dataclasses look their module up there
_spec.loader.exec_module(_np_plant)
numpy_params = _np_plant.numpy_params
plant_init = _np_plant.plant_init
plant_step = _np_plant.plant_step
simulate_batch_numpy = _np_plant.simulate_batch_numpy

RTOL = 1e-9
FLOAT_CHANNELS = ("omega", "length", "velocity", "force", "sensory", "contact_force",
                  "x1", "t_sec")


def _scaled_error(x, y):
    """max of |x - y| / (|x| + max|x| over the channel), channels on the last axis."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    axes = tuple(range(x.ndim - 1)) if x.ndim == 3 else None
    scale = np.max(np.abs(x), axis=axes, keepdims=x.ndim == 3)
    den = np.abs(x) + scale
    d = np.abs(x - y)
    ok = den > 0.0
    assert np.all(d[~ok] == 0.0)  # both exactly zero where the channel is all zero
    return float(np.max(d[ok] / den[ok])) if ok.any() else 0.0


def _compare(params, pulses, theta0, omega0, ext):
    a = simulate_batch(params, pulses, theta0, omega0, ext)
    b = simulate_batch_numpy(params, pulses, theta0, omega0, ext)
    assert np.all(np.isfinite(a.theta)) and np.all(np.isfinite(b["theta"]))
    d = np.abs(a.theta - b["theta"])
    assert np.all(d <= RTOL * np.abs(a.theta) + 1e-12), f"theta: max diff {d.max():.3e} rad"
    for k in FLOAT_CHANNELS:
        err = _scaled_error(getattr(a, k), b[k])
        assert err <= RTOL, f"{k}: scaled error {err:.3e} > {RTOL}"
    np.testing.assert_array_equal(a.region, b["region"])
    np.testing.assert_array_equal(a.limit, b["limit"])
    np.testing.assert_array_equal(a.c0, b["c0"])
    np.testing.assert_array_equal(a.q_c, b["q_c"])
    return a, b


def _random_case(params, seed, n_pop, n_steps, rates):
    rng = np.random.default_rng(seed)
    rate = np.asarray(rates, dtype=np.float64)[:, None, None]
    pulses = rng.random((n_pop, n_steps, params.n_mu)) < rate
    theta0 = rng.uniform(0.3, 2.8, n_pop)
    omega0 = rng.uniform(-2.0, 2.0, n_pop)
    ext = rng.normal(0.0, 0.01, (n_pop, n_steps))  # [N m], ~a quarter of the weight torque
    return pulses, theta0, omega0, ext


def test_default_plant_random_pulse_trains():
    """Default mix (5 S + 2 FR + 1 FF per muscle), 5 individuals x 100 steps."""
    p = PlantParams()
    pulses, th0, om0, ext = _random_case(p, 11, 5, 100, [0.02, 0.1, 0.3, 0.6, 0.95])
    a, _ = _compare(p, pulses, th0, om0, ext)
    # the comparison exercised every branch of the motor-unit update
    seen = set(np.unique(a.region).tolist())
    assert seen == {0, 1, 2, 3, 4}, seen


def test_range_ends_stop_and_limits():
    """Tetani that drive the limb into the zero stop and onto the spring near pi."""
    p = PlantParams()
    n_steps = 80
    pulses = np.zeros((2, n_steps, p.n_mu), dtype=bool)
    m1 = p.mu_muscle == 0
    pulses[0][:, m1] = True   # muscle 1 pulls toward theta = 0
    pulses[1][:, ~m1] = True  # muscle 2 pulls toward pi
    a, _ = _compare(p, pulses, np.array([0.2, 2.9]), np.array([-1.0, 1.0]), None)
    assert a.theta[0].min() < p.chi_rad  # inside the zero-stop zone
    assert a.theta[1].max() > np.pi - p.chi_rad  # inside the joint-spring zone
    assert a.afferent("noci_0")[0].max() > 0.0
    assert a.afferent("noci_pi")[1].max() > 0.0


def test_obstacle_other_mix_desensitization():
    """Obstacle contact (cutaneous), a different unit mix, 1 ms steps and a volley
    long enough to desensitize the end plates (C0 leaves its nominal value)."""
    p = PlantParams(mix_1_S=3, mix_1_FR=1, mix_1_FF=2, mix_2_S=2, mix_2_FR=0, mix_2_FF=1,
                    obstacle_enabled=True, obstacle_angle_rad=1.6, obstacle_dir=1,
                    desens_volley_aps=5, dt_s=0.002)
    n_steps = 100
    rng = np.random.default_rng(5)
    pulses = rng.random((3, n_steps, p.n_mu)) < 0.3
    m2 = p.mu_muscle == 1
    pulses[0][:, m2] = True  # sustained volley of muscle 2 into the obstacle
    a, _ = _compare(p, pulses, np.array([1.45, 1.2, 2.0]), np.array([0.5, 0.0, -0.5]), None)
    assert a.contact_force.max() > 0.0
    assert a.afferent("cutaneous").max() > 0.0
    c0_nom = p.mu_c0_gf
    assert np.any(a.c0[0][:, m2] < c0_nom[m2] * 0.99)


def test_step_functions_match_simulate_batch_numpy():
    """plant_init + plant_step driven by hand give the dict simulate_batch_numpy records."""
    p = PlantParams()
    pulses, th0, om0, ext = _random_case(p, 3, 3, 30, [0.2, 0.5, 0.8])
    out = simulate_batch_numpy(p, pulses, th0, om0, ext)
    P = numpy_params(p)
    with np.errstate(all="ignore"):
        s = plant_init(P, th0, om0)
        for t in range(pulses.shape[1]):
            plant_step(P, s, pulses[:, t], ext[:, t])
    np.testing.assert_array_equal(s.theta, out["theta"][:, -1])
    np.testing.assert_array_equal(s.tsec, out["t_sec"][:, -1])
    np.testing.assert_array_equal(s.sens, out["sensory"][:, -1])


def test_refuses_finite_difference_dprime():
    with pytest.raises(ValueError, match="analytic"):
        simulate_batch_numpy(PlantParams(dprime="finite_difference"),
                             np.zeros((1, 2, 16), dtype=bool), 1.0)


def test_record_units_false_omits_unit_arrays():
    p = PlantParams()
    pulses = np.ones((2, 10, p.n_mu), dtype=bool)
    full = simulate_batch_numpy(p, pulses, 1.0)
    lean = simulate_batch_numpy(p, pulses, 1.0, record_units=False)
    assert "t_sec" not in lean and "t_sec" in full
    np.testing.assert_array_equal(full["theta"], lean["theta"])
    assert full["sensory"].shape == (2, 10, L.N_SENS)


def test_geometry_matches_law_of_cosines():
    """The reference's (3c)/(3d) and (47c)/(47d) (the kernel's forms) against the
    law of cosines, an independent derivation of the same triangle:
    l1^2 = (L2 - L1)^2 + 4 L1 L2 sin^2(theta/2), l2^2 = (L2 - L3)^2 + 4 L2 L3 cos^2(theta/2),
    dl1/dtheta = L1 L2 sin(theta) / l1, dl2/dtheta = -L2 L3 sin(theta) / l2.

    Away from the range ends only: the law-of-sines forms are 0/0 at 0 and pi and
    lose digits near them (dl/dtheta is off by ~1e-6 relative 1e-3 rad from an end,
    by O(1) 1e-5 rad from it); the ends themselves use the seed's limits.
    """
    p = PlantParams()
    P = numpy_params(p)
    L1, L2, L3 = p.L1_m, p.L2_m, p.L3_m
    theta = np.concatenate([np.linspace(0.01, np.pi - 0.01, 2001), [0.0, np.pi]])
    with np.errstate(all="ignore"):
        g = _np_plant._geometry(theta, P.pj)
    l1, l2, dl1, dl2 = g[4], g[5], g[6], g[7]
    r1 = np.sqrt((L2 - L1) ** 2 + 4.0 * L1 * L2 * np.sin(0.5 * theta) ** 2)
    r2 = np.sqrt((L2 - L3) ** 2 + 4.0 * L2 * L3 * np.cos(0.5 * theta) ** 2)
    np.testing.assert_allclose(l1, r1, rtol=1e-13, atol=0)
    np.testing.assert_allclose(l2, r2, rtol=1e-13, atol=0)
    np.testing.assert_allclose(dl1, L1 * L2 * np.sin(theta) / r1, rtol=0, atol=1e-10)  # [m/rad]
    np.testing.assert_allclose(dl2, -L2 * L3 * np.sin(theta) / r2, rtol=0, atol=1e-10)
    assert dl1[-2] == dl1[-1] == dl2[-2] == dl2[-1] == 0.0  # seed V.C: zero at the ends
