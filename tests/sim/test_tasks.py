"""Tasks: validation of the task models and deterministic episode generation."""

import math

import numpy as np
import pytest

from neuroevo.errors import UserError
from neuroevo.sim.tasks import TASKS, HoldTask, PerturbTask, ReachTask, TrackTask, WithdrawTask, make_task
from plant import PlantParams

DT = 0.01
PLANT = PlantParams()


@pytest.mark.parametrize("name", sorted(TASKS))
def test_episode_shapes_and_finiteness(name):
    task = make_task({"name": name, "episodes": 3, "duration_s": 2.0, "settle_s": 0.5})
    ep = task.make_episodes(seed=7, generation=0, dt=DT, plant=PLANT)
    assert ep.theta0.shape == (3,) and ep.omega0.shape == (3,)
    assert ep.target.shape == (3, 200) and ep.ext_torque.shape == (3, 200)
    assert ep.settle_steps == 50
    for a in (ep.theta0, ep.omega0, ep.target, ep.ext_torque):
        assert a.dtype == np.float64 and np.all(np.isfinite(a))
    if ep.force_ref is None:
        assert np.all((ep.target > 0) & (ep.target < math.pi))
    else:  # a force task tells the wanted force as level * pi, 0 at a ramp's ends
        assert np.all((ep.target >= 0) & (ep.target < math.pi))
    assert np.all((ep.theta0 > 0) & (ep.theta0 < math.pi))


#: tasks whose episodes have nothing to draw (a fixed ramp), the same for every seed
SEED_FREE = {"force_ramp"}


@pytest.mark.parametrize("name", sorted(TASKS))
def test_same_seed_same_episodes_different_seed_different(name):
    task = make_task({"name": name, "episodes": 2, "duration_s": 3.0})
    a = task.make_episodes(1, 0, DT, plant=PLANT)
    b = task.make_episodes(1, 0, DT, plant=PLANT)
    c = task.make_episodes(2, 0, DT, plant=PLANT)
    for f in ("theta0", "omega0", "target", "ext_torque"):
        assert np.array_equal(getattr(a, f), getattr(b, f))
    differs = [not np.array_equal(getattr(a, f), getattr(c, f)) for f in ("theta0", "target", "ext_torque")]
    if name in SEED_FREE:
        assert not any(differs), "a seed-free task must give the same episodes for every seed"
    else:
        assert any(differs), "a different seed must give different episodes"


def test_resample_each_generation():
    fixed = HoldTask(episodes=2, resample_each_generation=False)
    fresh = HoldTask(episodes=2, resample_each_generation=True)
    assert np.array_equal(fixed.make_episodes(3, 0, DT).theta0, fixed.make_episodes(3, 5, DT).theta0)
    assert not np.array_equal(fresh.make_episodes(3, 0, DT).theta0, fresh.make_episodes(3, 5, DT).theta0)
    # episodes of one generation differ from each other
    th = fresh.make_episodes(3, 1, DT).theta0
    assert th[0] != th[1]


def test_hold_degrees_to_radians():
    ep = HoldTask(target_deg=45.0, theta0_deg=30.0, theta0_jitter_deg=0.0, episodes=1).make_episodes(0, 0, DT)
    assert np.all(ep.target == math.radians(45.0))
    assert ep.theta0[0] == math.radians(30.0)


def test_reach_steps_between_targets():
    task = ReachTask(targets_deg=[40.0, 80.0, 120.0], segment_s=0.5, duration_s=2.0, settle_s=0.1, episodes=2)
    ep = task.make_episodes(0, 0, DT)
    allowed = np.radians([40.0, 80.0, 120.0])
    for e in range(2):
        segs = ep.target[e].reshape(4, 50)
        assert np.all(segs == segs[:, :1])            # constant within a segment
        assert np.all(np.diff(segs[:, 0]) != 0)       # a step at each boundary
        assert np.all(np.isin(segs[:, 0], allowed))
        assert ep.theta0[e] == segs[0, 0]
    rnd = ReachTask(targets_deg=[40.0, 80.0], order="random", segment_s=0.5, duration_s=2.0, settle_s=0.1)
    segs = rnd.make_episodes(0, 0, DT).target[0].reshape(4, 50)[:, 0]
    assert np.all(np.diff(segs) != 0)


def test_track_is_sum_of_sinusoids():
    task = TrackTask(center_deg=90.0, amplitudes_deg=[10.0], frequencies_hz=[0.5], duration_s=4.0, episodes=2)
    ep = task.make_episodes(0, 0, DT)
    y = ep.target - math.radians(90.0)
    assert np.max(np.abs(y)) <= math.radians(10.0) + 1e-12
    assert np.max(np.abs(y)) > math.radians(9.9)     # two full periods reach the peak
    assert not np.array_equal(ep.target[0], ep.target[1])  # phases differ per episode
    assert ep.theta0[0] == ep.target[0, 0]


def test_perturb_pulses():
    task = PerturbTask(pulse_amplitude_nm=0.02, pulse_duration_s=0.1, pulse_interval_s=1.0,
                       first_pulse_s=0.5, timing_jitter_s=0.0, random_sign=False, duration_s=3.0, episodes=1)
    ext = task.make_episodes(0, 0, DT).ext_torque[0]
    on = ext != 0
    assert np.all(ext[on] == 0.02)
    assert on.sum() == 3 * 10                        # three pulses of 10 steps
    assert on[50] and not on[49] and on[59] and not on[60]


def test_withdraw_overrides_and_target_beyond_obstacle():
    task = WithdrawTask(obstacle_deg=110.0, theta0_deg=70.0, beyond_deg=30.0, episodes=1)
    ep = task.make_episodes(0, 0, DT)
    ov = ep.plant_overrides
    assert ov["obstacle_enabled"] is True and ov["obstacle_dir"] == 1
    assert ov["obstacle_angle_rad"] == math.radians(110.0)
    assert np.all(ep.target == math.radians(140.0))
    other = WithdrawTask(obstacle_deg=50.0, theta0_deg=100.0, beyond_deg=20.0)
    assert other.obstacle_dir == -1
    assert np.all(other.make_episodes(0, 0, DT).target == math.radians(30.0))


@pytest.mark.parametrize("bad, needle", [
    ({"name": "hold", "bogus": 1}, "task.bogus"),
    ({"name": "nope"}, "task.name"),
    ({}, "task.name"),
    ({"name": "hold", "target_deg": 200}, "task.target_deg"),
    ({"name": "hold", "episodes": 0}, "task.episodes"),
    ({"name": "hold", "duration_s": 1.0, "settle_s": 2.0}, "settle_s"),
    ({"name": "track", "amplitudes_deg": [10.0]}, "frequencies_hz"),
    ({"name": "track", "center_deg": 170, "amplitudes_deg": [20.0], "frequencies_hz": [1.0]}, "center_deg"),
    ({"name": "withdraw", "obstacle_deg": 72.0, "theta0_deg": 70.0}, "obstacle"),
    ({"name": "reach", "targets_deg": [50.0]}, "task.targets_deg"),
])
def test_refusals_are_one_line_user_errors(bad, needle):
    with pytest.raises(UserError) as ei:
        make_task(bad)
    msg = str(ei.value)
    assert needle in msg and "\n" not in msg


def test_bad_dt_refused():
    with pytest.raises(UserError):
        HoldTask().make_episodes(0, 0, 0.0)


def test_withdraw_overrides_are_plant_params_keys():
    from plant import PlantParams

    base = PlantParams()
    ov = WithdrawTask(obstacle_deg=110.0, theta0_deg=70.0).plant_overrides()
    p = PlantParams.from_dict({**base.to_dict(), **ov})
    assert p.obstacle_enabled and p.obstacle_dir == 1
    assert p.obstacle_angle_rad == math.radians(110.0)


@pytest.mark.parametrize("name", sorted(TASKS))
def test_dump_round_trip_and_schema(name):
    from pydantic import TypeAdapter

    from neuroevo.sim.tasks import TaskConfig

    t = make_task({"name": name})
    assert make_task(t.model_dump(mode="json")) == t
    schema = TypeAdapter(TaskConfig).json_schema()
    assert "discriminator" in schema or "oneOf" in schema
