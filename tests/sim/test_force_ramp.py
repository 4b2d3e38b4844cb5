"""The ``force_ramp`` task and probe: the isometric force ramp that recruitment thresholds of
``levels`` controllers are measured on.  Expected values are computed by hand here."""
import math

import numpy as np
import pytest

from neuroevo.errors import UserError
from neuroevo.sim.evaluate import task_plant
from neuroevo.sim.probes import PROBES, resolve_probe
from neuroevo.sim.tasks import ForceRampTask, make_task
from plant import PlantParams

PLANT = PlantParams()
DT = 0.01
#: F1_max at 90 deg with the default plant [N] (the levels tests' figure, checked there
#: against a tetanus in test_loads)
F1 = 6.306125883895922


def test_target_and_reference_by_hand():
    t = ForceRampTask(peak_fraction=0.2, rise_s=4.0, fall_s=4.0, duration_s=10.0, score_from=0.05)
    ep = t.make_episodes(5, 0, DT, plant=task_plant(t, PLANT))
    assert ep.n_steps == 1000 and ep.n_episodes == 1
    # step k starts at k * 0.01 s: 0.2 * t / 4 on the way up, 0.2 * (1 - (t - 4) / 4) down, then 0
    for k, r in [(0, 0.0), (100, 0.05), (200, 0.1), (400, 0.2), (600, 0.1), (800, 0.0), (950, 0.0)]:
        assert ep.target[0, k] == pytest.approx(r * math.pi, abs=1e-12)
    # the reference is r F1_max where r >= 0.05, else 0 (not scored)
    assert ep.force_ref[0, 99] == 0.0                      # r = 0.0495
    assert ep.force_ref[0, 100] == pytest.approx(0.05 * F1, rel=1e-12)
    assert ep.force_ref[0, 400] == pytest.approx(0.2 * F1, rel=1e-12)
    assert ep.force_ref[0, 701] == 0.0                     # r = 0.0495 on the way down
    assert np.count_nonzero(ep.force_ref) == 601           # steps 100..700
    # the limb rests on the support: the obstacle at the task angle, extension side
    assert ep.plant_overrides == {"obstacle_enabled": True,
                                  "obstacle_angle_rad": math.radians(90.0), "obstacle_dir": 1}
    assert np.all(ep.theta0 == math.radians(90.0))


def test_the_probe_is_registered_and_fixed():
    p = resolve_probe("force_ramp")
    assert isinstance(p["task"], ForceRampTask)
    assert p["task"].peak_fraction == 0.25 and p["threshold_window_s"] == [0.0, 10.0]
    # every key written out, so that a changed default cannot move the probe
    assert set(PROBES["force_ramp"]["task"]) == set(p["task_dict"])


@pytest.mark.parametrize("over, key", [
    ({"rise_s": 15.0, "fall_s": 10.0}, "rise_s + fall_s"),
    ({"peak_fraction": 1.0}, "peak_fraction"),
    ({"score_from": -0.1}, "score_from"),
])
def test_bad_input_names_the_key(over, key):
    with pytest.raises(UserError, match=key.split()[0]):
        make_task({"name": "force_ramp", **over})


def test_a_peak_that_lifts_the_limb_is_refused():
    # at 90 deg the weight is about 0.26 of muscle 1's maximal torque (the levels task's bound)
    t = ForceRampTask(peak_fraction=0.6)
    with pytest.raises(UserError, match="task.peak_fraction: .* lifts the limb off its support"):
        t.make_episodes(0, 0, DT, plant=task_plant(t, PLANT))
