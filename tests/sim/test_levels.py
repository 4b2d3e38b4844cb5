"""The ``levels`` task (issue 20 section 5): the order of the levels drawn per episode,
the force reference, the isometric support, the relative-error score against a hand
computation from the trace, and its bad inputs."""
import math

import numpy as np
import pytest

import genomes
import neuroevo
from neuroevo.errors import UserError
from neuroevo.sim.evaluate import task_plant
from neuroevo.sim.task_base import TASK_STREAM
from neuroevo.sim.tasks import LevelsTask, make_task
from plant import PlantParams

PLANT = PlantParams()
DT = 0.01
LEVELS = (0.02, 0.05, 0.10, 0.20)       # the issue's defaults


def _order_by_hand(seed, episode, n=4, rounds=1):
    """The order drawn straight from the episode's SeedSequence (not the task's code)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0, TASK_STREAM, episode]))
    return np.concatenate([rng.permutation(n) for _ in range(rounds)])


def test_defaults_are_the_issues():
    t = LevelsTask()
    assert tuple(t.force_levels) == LEVELS and t.level_time_s == 4.0 and t.duration_s == 16.0
    assert t.level_settle_time_s == 1.0 and t.angle_deg == 90.0


@pytest.mark.parametrize("seed", [0, 7])
def test_order_drawn_per_episode_from_the_named_stream(seed):
    t = LevelsTask(episodes=3)
    params = task_plant(t, PLANT)
    ep = t.make_episodes(seed, 0, DT, plant=params)
    assert ep.n_steps == 1600
    for e in range(3):
        order = _order_by_hand(seed, e)
        for s in range(4):
            seg = ep.target[e, s * 400:(s + 1) * 400]
            assert np.all(seg == LEVELS[order[s]] * math.pi)
    # a second round is a fresh permutation of the same stream
    t2 = LevelsTask(episodes=1, duration_s=32.0, level_s=4.0)
    ep2 = t2.make_episodes(seed, 0, DT, plant=task_plant(t2, PLANT))
    order = _order_by_hand(seed, 0, rounds=2)
    assert [ep2.target[0, s * 400] / math.pi for s in range(8)] == [LEVELS[i] for i in order]


def test_force_reference_and_scored_window():
    t = LevelsTask(episodes=2)
    params = task_plant(t, PLANT)
    ep = t.make_episodes(3, 0, DT, plant=params)
    # F1_max at 90 deg: 6.306 N (neuroevo.sim.loads, checked against a tetanus in test_loads)
    f1 = 6.306125883895922
    for e in range(2):
        order = _order_by_hand(3, e)
        for s in range(4):
            seg = ep.force_ref[e, s * 400:(s + 1) * 400]
            assert np.all(seg[:100] == 0.0)                       # the first 1 s is not scored
            assert np.allclose(seg[100:], LEVELS[order[s]] * f1, rtol=1e-12)
    # the support: obstacle on at 90 deg on the extension side, the limb starting on it
    assert ep.plant_overrides == {"obstacle_enabled": True, "obstacle_angle_rad": math.pi / 2,
                                  "obstacle_dir": 1}
    assert np.all(ep.theta0 == math.pi / 2) and np.all(ep.ext_torque == 0.0)


@pytest.mark.parametrize("kernel", ["lockstep", "pair"])
def test_score_is_the_relative_force_error_by_hand(kernel):
    t = LevelsTask(episodes=2, duration_s=4.0)                 # 1 s levels, 0.25 s unscored
    enc = genomes.make_encoding("direct", n_cmd=2, n_inter=2)
    g = enc.random_genomes(np.random.default_rng(11), 3)
    m = neuroevo.evaluate(g, enc, t, PLANT, seed=5, generation=0, kernel=kernel,
                          trace_individuals=[0, 1, 2])
    f1max = 6.306125883895922
    for row in range(3):
        tr = m.trace[row]
        for e in range(2):
            if m.diverged[row, e]:
                continue
            order = _order_by_hand(5, e)
            errs = []
            for s in range(4):
                level = LEVELS[order[s]] * f1max
                f = tr["force"][e, s * 100 + 25:(s + 1) * 100, 0]  # muscle 1, scored steps
                errs.append(np.mean(((f - level) / level) ** 2))
            want = math.sqrt(np.mean(errs))                   # each level weighs the same
            assert m.error_rms[row, e] == pytest.approx(want, rel=1e-12)
            # isometric: the support holds the limb up (it sinks in by its indentation only),
            # and the limb leaves it only after muscle 1 pulled more than the weight, which is
            # 0.26 of its maximal torque at 90 deg, above the highest level
            th = tr["theta"][e]
            assert np.all(th < math.pi / 2 + 0.02)
            lifted = th < math.pi / 2 - 0.005
            if lifted.any():
                first = int(np.argmax(lifted))
                assert tr["force"][e, :first + 1, 0].max() > 0.2 * f1max


def test_other_tasks_score_the_angle_error():
    from neuroevo.sim.tasks import HoldTask

    ep = HoldTask().make_episodes(0, 0, DT)
    assert ep.force_ref is None


@pytest.mark.parametrize("d, key, what", [
    ({"force_levels": [0.0, 0.1]}, "task.force_levels.0", "greater than 0"),
    ({"force_levels": [0.1, 1.0]}, "task.force_levels.1", "less than 1"),
    ({"force_levels": [0.1, -0.2]}, "task.force_levels.1", "greater than 0"),
    ({"duration_s": 10.0, "level_s": 4.0}, "task", "whole number of rounds"),
    ({"level_settle_s": 4.0}, "task", "level_settle_s"),
])
def test_bad_levels_one_line_naming_the_key(d, key, what):
    with pytest.raises(UserError) as ei:
        make_task({"name": "levels", **d})
    msg = str(ei.value)
    assert msg.startswith(key) and what in msg and "\n" not in msg


def test_a_level_that_lifts_the_limb_off_its_support_is_refused():
    t = LevelsTask(force_levels=[0.1, 0.5])
    with pytest.raises(UserError) as ei:
        t.make_episodes(0, 0, DT, plant=task_plant(t, PLANT))
    assert str(ei.value).startswith("task.force_levels: the level 0.5") and "load_nm" in str(ei.value)
    # pressed down by an extra load it is held
    t = LevelsTask(force_levels=[0.1, 0.5], load_nm=0.05)
    t.make_episodes(0, 0, DT, plant=task_plant(t, PLANT))


def test_cli_validate_bad_level_exit_2(tmp_path, capsys):
    from neuroevo.cli import main

    y = tmp_path / "bad.yaml"
    y.write_text("task: {name: levels, force_levels: [0.02, 1.5]}\n")
    assert main(["validate", str(y)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "task.force_levels.1" in err
