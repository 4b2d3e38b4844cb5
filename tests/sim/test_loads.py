"""Task loads: the limb's maximal isometric torque against a simulation; hold/ramp loads; refusals."""

import math
import pathlib

import numpy as np
import pytest

from neuroevo.errors import UserError
from neuroevo.sim.loads import holding_capacity_nm, max_flexor_torque_nm
from neuroevo.sim.tasks import HoldTask, RampTask, make_task
from plant import PlantParams, simulate_batch

DT = 0.01
PLANT = PlantParams()
TH90 = math.pi / 2


def test_max_torque_and_capacity_at_90_deg_default_plant():
    tmax = max_flexor_torque_nm(PLANT, TH90)
    cap = holding_capacity_nm(PLANT, TH90)
    bound = PLANT.peak_muscle_torque_Nm[0]          # L1 f sum C0 (moment arm factor sin = 1)
    # muscle 1 is on the plateau of A at 90 deg: within 1 % of the sin = 1 bound, not above it
    # by more than its small passive tension
    assert 0.99 * bound < tmax < 1.0 * bound
    # the capacity: T_max less the weight (m g L_com at 90 deg) and muscle 2's passive torque
    weight = PLANT.peak_weight_torque_Nm
    assert cap < tmax - weight
    assert cap == pytest.approx(tmax - weight, rel=0.01)
    # the science notes: mass 0.08 kg makes the weight about 70 % of the maximal torque
    heavy = PlantParams.from_dict({**PLANT.to_dict(), "mass_kg": 0.08})
    assert 0.65 < heavy.peak_weight_torque_Nm / max_flexor_torque_nm(heavy, TH90) < 0.75


def _tetanus_against_load(params, theta, fractions, n_steps=50):
    """Muscle 1 tetanised from step 0, the limb at ``theta`` against an obstacle on its flexion
    side (an isometric dynamometer).  The external torque starts at minus the weight and passive
    torques (so the limb rests at the obstacle before the force builds) and ramps over
    0.1..0.35 s to ``fraction * C(theta)``.  Returns the batch trajectory."""
    p = PlantParams.from_dict({**params.to_dict(), "obstacle_enabled": True,
                               "obstacle_angle_rad": theta, "obstacle_dir": -1,
                               "obstacle_stiffness_Nm_per_rad": 20.0})
    cap = holding_capacity_nm(p, theta)
    pre = -(max_flexor_torque_nm(p, theta) - cap)
    t = (np.arange(n_steps) + 1) * p.dt_s
    shape = np.clip((t - 0.1) / 0.25, 0.0, 1.0)
    fr = np.asarray(fractions)[:, None]
    ext = pre + (fr * cap - pre) * shape[None, :]
    pulses = np.zeros((len(fractions), n_steps, p.n_mu), dtype=bool)
    pulses[:, :, np.asarray(p.mu_muscle) == 0] = True
    return p, simulate_batch(p, pulses, theta, 0.0, ext)


@pytest.mark.parametrize("theta_deg", [90.0, 60.0, 30.0])
def test_a_tetanised_flexor_holds_just_below_capacity_and_gives_way_just_above(theta_deg):
    # Desensitization is pushed to 50 APs (0.5 s) and the SEC time constants cut to 20 ms so that
    # the isometric force settles before C0 drops (neither changes the steady force C0 A).
    fast = PlantParams.from_dict({**PLANT.to_dict(), "desens_volley_aps": 50, "tau_B_S_ms": 20.0,
                                  "tau_B_FR_ms": 20.0, "tau_B_FF_ms": 20.0})
    th = math.radians(theta_deg)
    p, tr = _tetanus_against_load(fast, th, [0.96, 1.04])
    c0n = np.asarray(p.mu_c0_gf)
    assert np.all(tr.c0 == c0n)                          # nominal C0 throughout: no desensitization
    last = slice(40, 50)                                 # 0.41-0.50 s, the load at its final value
    below, above = 0, 1
    assert np.all(tr.contact_force[below, last] > 0.0)   # held: still pressed against the stop
    assert np.all(tr.contact_force[above, last] == 0.0)  # given way: off the stop ...
    assert tr.theta[above, -1] > th + math.radians(0.05) and tr.theta[above, -1] > tr.theta[below, -1]  # ... extending
    # the muscle force it settles to is the computed isometric maximum (within 1 %)
    from neuroevo.sim.loads import flexor_forces
    f1max, _ = flexor_forces(p, th)
    assert tr.force[below, -1, 0] == pytest.approx(f1max, rel=0.01)


def test_hold_load_nm_and_load_fraction():
    ep = HoldTask(load_nm=0.05, episodes=2).make_episodes(0, 0, DT, plant=PLANT)
    assert np.all(ep.ext_torque == 0.05)
    tmax = max_flexor_torque_nm(PLANT, TH90)
    ep = HoldTask(load_fraction=0.5, episodes=2).make_episodes(0, 0, DT, plant=PLANT)
    assert np.all(ep.ext_torque == 0.5 * tmax)
    # per-episode targets: the fraction is of T_max at each episode's own target
    jit = HoldTask(load_fraction=0.3, target_jitter_deg=20.0, episodes=3).make_episodes(4, 0, DT, plant=PLANT)
    for e in range(3):
        assert np.all(jit.ext_torque[e] == 0.3 * max_flexor_torque_nm(PLANT, jit.target[e, 0]))
    assert len(set(jit.ext_torque[:, 0].tolist())) == 3


def test_hold_load_rise():
    ep = HoldTask(load_nm=0.04, load_rise_s=0.5, episodes=1).make_episodes(0, 0, DT, plant=PLANT)
    ext = ep.ext_torque[0]
    # step k starts at t = k dt: 0 at t = 0, half at 0.25 s, full from 0.5 s on
    assert ext[0] == 0.0 and ext[25] == pytest.approx(0.02, rel=1e-12)
    assert np.all(ext[50:] == 0.04) and np.all(np.diff(ext[:51]) > 0)


def test_hold_without_load_is_todays_episodes():
    a = HoldTask(episodes=3).make_episodes(5, 0, DT, plant=PLANT)
    b = HoldTask(episodes=3).make_episodes(5, 0, DT)
    for f in ("theta0", "omega0", "target", "ext_torque"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    assert not a.ext_torque.any()


def test_ramp_profile_by_hand():
    r = RampTask(duration_s=10.0, settle_s=0.5, start_s=1.0, rise_s=4.0, plateau_s=2.0, fall_s=2.0,
                 peak_fraction=0.5, theta0_jitter_deg=0.0, episodes=1)
    ext = r.make_episodes(0, 0, DT, plant=PLANT).ext_torque[0]
    peak = 0.5 * max_flexor_torque_nm(PLANT, TH90)
    # step k starts at t = k dt: 0 until 1 s, 1/4 at 2 s, the peak on 5..7 s, half at 8 s, 0 from 9 s
    assert np.all(ext[:101] == 0.0)
    assert ext[200] == pytest.approx(0.25 * peak, rel=1e-12)
    assert np.all(ext[500:701] == pytest.approx(peak, rel=1e-12))
    assert ext[800] == pytest.approx(0.5 * peak, rel=1e-12)
    assert np.all(ext[900:] == 0.0)
    assert np.all(np.diff(ext[100:500]) > 0) and np.all(np.diff(ext[700:900]) < 0)
    # default: a symmetric triangle filling the episode
    d = make_task({"name": "ramp", "duration_s": 20.0})
    assert d.rise_time_s == 10.0 and d.fall_time_s == 10.0 and d.plateau_s == 0.0


def test_ramp_is_deterministic():
    r = RampTask(episodes=2, duration_s=4.0, theta0_jitter_deg=0.0)
    a = r.make_episodes(1, 0, DT, plant=PLANT)
    b = r.make_episodes(99, 7, DT, plant=PLANT)
    for f in ("theta0", "omega0", "target", "ext_torque"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    assert np.array_equal(a.ext_torque[0], a.ext_torque[1])


@pytest.mark.parametrize("task, needle, inside", [
    ({"name": "hold", "load_fraction": 0.8}, "task.load_fraction", {"load_fraction": 0.73}),
    ({"name": "hold", "load_nm": 0.2}, "task.load_nm", {"load_nm": 0.11}),
    ({"name": "ramp", "peak_fraction": 0.9}, "task.peak_fraction", {"peak_fraction": 0.73}),
    # 0.73 of T_max can be held at 90 deg (capacity 0.741 of it) but not at 130 deg (0.709)
    ({"name": "hold", "load_fraction": 0.73, "target_jitter_deg": 40.0}, "task.load_fraction",
     {"target_jitter_deg": 0.0}),
])
def test_a_load_beyond_the_limb_is_a_one_line_error(task, needle, inside):
    t = make_task(task)
    with pytest.raises(UserError) as ei:
        t.make_episodes(0, 0, DT, plant=PLANT)
    msg = str(ei.value)
    assert needle in msg and "\n" not in msg and "beyond" in msg
    make_task({**task, **inside}).make_episodes(0, 0, DT, plant=PLANT)   # just inside: accepted


def test_fraction_loads_need_the_plant():
    with pytest.raises(UserError, match="need the plant"):
        HoldTask(load_fraction=0.2).make_episodes(0, 0, DT)
    with pytest.raises(UserError, match="need the plant"):
        RampTask().make_episodes(0, 0, DT)


@pytest.mark.parametrize("task, needle", [
    ({"name": "hold", "load_nm": 0.1, "load_fraction": 0.1}, "at most one"),
    ({"name": "hold", "load_fraction": 1.5}, "task.load_fraction"),
    ({"name": "hold", "load_nm": -0.1}, "task.load_nm"),
    ({"name": "ramp", "duration_s": 10.0, "rise_s": 6.0}, "fit in duration_s"),
    ({"name": "ramp", "duration_s": 10.0, "start_s": 4.0, "plateau_s": 6.0}, "leaves no time"),
    ({"name": "ramp", "peak_fraction": 0.0}, "task.peak_fraction"),
    ({"name": "hold", "load_nm": 0.05, "load_rise_s": -1.0}, "task.load_rise_s"),
])
def test_bad_load_keys_refused(task, needle):
    with pytest.raises(UserError) as ei:
        make_task(task)
    assert needle in str(ei.value) and "\n" not in str(ei.value)


def test_cli_refuses_a_load_beyond_the_limb_with_exit_2(tmp_path, capsys):
    from neuroevo.cli import main

    f = tmp_path / "heavy.yaml"
    f.write_text("name: heavy\npopulation: 4\ngenerations: 1\nplant: {mass_kg: 0.08}\n"
                 "task: {name: hold, duration_s: 1.0, settle_s: 0.5, load_fraction: 0.4}\n")
    code = main(["run", str(f), "--out", str(tmp_path / "out"), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "task.load_fraction" in err and "beyond" in err
    assert "heavy.yaml:5" in err
    assert not (tmp_path / "out").exists()
