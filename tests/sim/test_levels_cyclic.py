"""The cyclic ``levels`` task (issue 21 section 2, the energy study's 3 Hz cyclic force against a
slow isometric level of the same mean; Lai, Biewener & Wakeling 2018): the target against a
hand computation, the error normalised by the level's mean force (a force at the mean scores
a / sqrt(2) on whole cycles, computed by hand), the peak of the cycle in the support check,
bad input, and the config hash of an experiment that leaves the new keys unset."""
import math
import pathlib

import numpy as np
import pytest

import genomes
import neuroevo
from neuroevo.errors import UserError
from neuroevo.config import config_hash, load_experiment
from neuroevo.sim.closed_loop import run_closed_loop
from neuroevo.sim.evaluate import task_plant
from neuroevo.sim.lockstep import run_lockstep
from neuroevo.sim.task_base import TASK_STREAM
from neuroevo.sim.tasks import LevelsTask, make_task
from plant import PlantParams

ROOT = pathlib.Path(__file__).resolve().parents[2]
PLANT = PlantParams()
DT = 0.01
#: F1_max at 90 deg [N] (as in test_levels.py: neuroevo.sim.loads, checked against a tetanus)
F1MAX = 6.306125883895922
KERNELS = {"lockstep": run_lockstep, "pair": run_closed_loop}


def _order_by_hand(seed, episode, n):
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0, TASK_STREAM, episode]))
    return rng.permutation(n)


def _shape_by_hand(k_in, f, a):
    """1 + a sin(2 pi f t) at t = k_in * dt, one math.sin at a time (not the task's libm array)."""
    return 1.0 + a * math.sin(2.0 * math.pi * f * k_in * DT)


def test_target_and_reference_by_hand():
    """Steps 0, 1, 7, 99, 100 and 399 of each 4 s level, and the restart of the phase at the start
    of the next level (the target there is the level itself: sin 0 = 0)."""
    t = LevelsTask(episodes=2, force_levels=[0.05, 0.10], duration_s=8.0, cycle_hz=3.0)
    assert t.cycle_amplitude == 0.5                                   # the default amplitude
    ep = t.make_episodes(4, 0, DT, plant=task_plant(t, PLANT))
    for e in range(2):
        order = _order_by_hand(4, e, 2)
        for s in range(2):
            lv = (0.05, 0.10)[order[s]]
            for k_in in (0, 1, 7, 99, 100, 250, 399):
                k = 400 * s + k_in
                want = lv * _shape_by_hand(k_in, 3.0, 0.5)
                assert ep.target[e, k] == pytest.approx(want * math.pi, rel=1e-13, abs=0.0)
                if k_in < 100:                                        # the first 1 s is not scored
                    assert ep.force_ref[e, k] == 0.0 and ep.force_norm[e, k] == 0.0
                else:
                    assert ep.force_ref[e, k] == pytest.approx(want * F1MAX, rel=1e-12)
                    assert ep.force_norm[e, k] == pytest.approx(lv * F1MAX, rel=1e-12)
            assert ep.target[e, 400 * s] == pytest.approx(lv * math.pi, rel=1e-15)
    # 3 Hz over the 3 s scored window: 9 whole cycles, the target's mean over it is the level
    seg = ep.force_ref[0, 100:400]
    assert seg.mean() == pytest.approx(ep.force_norm[0, 100], rel=1e-12)
    # a = 0.2 at 1.5 Hz over 1 s levels (1.5 cycles: an episode-wide phase would start the second
    # level at pi): step 10 (0.1 s) of either level is 1 + 0.2 sin(0.3 pi) = 1 + 0.2 * 0.80902
    t2 = LevelsTask(episodes=1, force_levels=[0.1, 0.2], duration_s=2.0, cycle_hz=1.5,
                    cycle_amplitude=0.2)
    ep2 = t2.make_episodes(0, 0, DT, plant=task_plant(t2, PLANT))
    lv2 = np.array([0.1, 0.2])[_order_by_hand(0, 0, 2)]
    for s in range(2):
        assert ep2.target[0, 100 * s + 10] == pytest.approx(
            lv2[s] * (1 + 0.2 * 0.8090169943749475) * math.pi, rel=1e-13)


def test_constant_level_has_no_normaliser_and_the_same_target():
    t = LevelsTask(episodes=2)
    ep = t.make_episodes(3, 0, DT, plant=task_plant(t, PLANT))
    assert ep.force_norm is None
    t0 = LevelsTask(episodes=2, cycle_hz=0.0, cycle_amplitude=0.0)
    ep0 = t0.make_episodes(3, 0, DT, plant=task_plant(t0, PLANT))
    assert np.array_equal(ep0.target, ep.target) and np.array_equal(ep0.force_ref, ep.force_ref)


def _net(n_pop, seed=11):
    """Random direct-encoding networks (whatever force they make: the test below needs none)."""
    enc = genomes.make_encoding("direct", n_cmd=2, n_inter=2)
    return enc.decode(enc.random_genomes(np.random.default_rng(seed), n_pop))


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_a_force_at_the_mean_scores_a_over_sqrt2(kernel):
    """The kernels' error is ``(F_1 - F_ref) / F_norm``: a reference that is the pair's own force
    plus ``a M sin(2 pi f t)`` over whole cycles, normalised by a constant M, scores exactly the
    RMS of ``a sin``, ``a / sqrt(2)`` (the mean of sin^2 over N equally spaced samples of m whole
    cycles, N > 2m, is 1/2), whatever the force; divided by the reference instead it would not."""
    run = KERNELS[kernel]
    t = LevelsTask(episodes=1, force_levels=[0.1], duration_s=4.0)
    params = task_plant(t, PLANT)
    ep = t.make_episodes(0, 0, DT, plant=params)
    pa = params.kernel_arrays()
    net = _net(1)
    _s, _k, div, tr = run(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                          ep.settle_steps, record=True, force_ref=ep.force_ref)
    assert not div.any()
    from neuroevo.sim.closed_loop import trace_columns
    f1 = tr[0, :, trace_columns(pa.pmu.shape[1], net.n_in)["force"].start]   # muscle 1 [N]
    n = ep.n_steps
    a, f, m = 0.5, 3.0, 0.1 * F1MAX
    k = np.arange(n)
    scored = k >= 100                                              # 3 s = 9 cycles of 3 Hz
    wave = np.array([math.sin(2 * math.pi * f * (kk - 100) * DT) for kk in k])
    ref = np.where(scored, f1 + a * m * wave, 0.0)[None, :]
    norm = np.where(scored, m, 0.0)[None, :]
    s2, _k2, div2, _ = run(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                           ep.settle_steps, force_ref=ref, force_norm=norm)
    assert not div2.any()
    assert s2["error_rms"][0, 0] == pytest.approx(a / math.sqrt(2.0), rel=1e-12)
    # with no normaliser the kernel divides by the reference, as before: another figure
    s3, *_ = run(net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque,
                 ep.settle_steps, force_ref=ref)
    by_ref = math.sqrt(np.mean(((f1[scored] - ref[0, scored]) / ref[0, scored]) ** 2))
    assert s3["error_rms"][0, 0] == pytest.approx(by_ref, rel=1e-12)
    assert abs(by_ref - a / math.sqrt(2.0)) > 0.01


@pytest.mark.parametrize("kernel", sorted(KERNELS))
def test_normaliser_equal_to_the_reference_keeps_the_bits(kernel):
    """``force_norm = force_ref`` gives the bits of no normaliser (a constant level's path)."""
    run = KERNELS[kernel]
    t = LevelsTask(episodes=2, duration_s=4.0)
    params = task_plant(t, PLANT)
    ep = t.make_episodes(5, 0, DT, plant=params)
    pa = params.kernel_arrays()
    enc = genomes.make_encoding("direct", n_cmd=2, n_inter=2)
    net = enc.decode(enc.random_genomes(np.random.default_rng(11), 3))
    args = (net, pa.pj, pa.pmu, pa.pm, ep.theta0, ep.omega0, ep.target, ep.ext_torque, ep.settle_steps)
    a, *_ = run(*args, force_ref=ep.force_ref)
    b, *_ = run(*args, force_ref=ep.force_ref, force_norm=ep.force_ref.copy())
    assert all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("kernel", ["lockstep", "pair"])
def test_cyclic_score_by_hand_from_the_trace(kernel):
    """error_rms of random controllers on the cyclic task against the hand computation from
    their traces: ``sqrt(mean over levels of mean(((F_1 - target) / (level F1_max))^2))``, the
    target computed here with math.sin and the phase restarting at each level."""
    t = LevelsTask(episodes=2, force_levels=[0.05, 0.10], duration_s=2.0, cycle_hz=2.5,
                   cycle_amplitude=0.4)              # 1 s levels (2.5 cycles), 0.25 s unscored
    enc = genomes.make_encoding("direct", n_cmd=2, n_inter=2)
    g = enc.random_genomes(np.random.default_rng(11), 3)
    m = neuroevo.evaluate(g, enc, t, PLANT, seed=5, generation=0, kernel=kernel,
                          trace_individuals=[0, 1, 2])
    checked = 0
    for row in range(3):
        tr = m.trace[row]
        for e in range(2):
            if m.diverged[row, e]:
                continue
            order = _order_by_hand(5, e, 2)
            errs = []
            for s in range(2):
                mean = (0.05, 0.10)[order[s]] * F1MAX
                target = np.array([mean * _shape_by_hand(k_in, 2.5, 0.4) for k_in in range(25, 100)])
                f = tr["force"][e, s * 100 + 25:(s + 1) * 100, 0]   # muscle 1, scored steps
                errs.append(np.mean(((f - target) / mean) ** 2))
            assert m.error_rms[row, e] == pytest.approx(math.sqrt(np.mean(errs)), rel=1e-12)
            # the command neurons were told the instantaneous target (the trace's target column)
            assert tr["target"][e, 137] == pytest.approx(
                (0.05, 0.10)[order[1]] * _shape_by_hand(37, 2.5, 0.4) * math.pi, rel=1e-13)
            checked += 1
    assert checked >= 2


def test_support_check_uses_the_crest_of_the_cycle():
    """At 90 deg the weight is 0.26 of muscle 1's maximal force (test_levels.py): a 0.2 level
    holds the limb down when constant and at a = 0.2 (crest 0.24), not at a = 0.5 (crest 0.3)."""
    for a, ok in ((0.2, True), (0.5, False)):
        t = LevelsTask(force_levels=[0.2], duration_s=4.0, cycle_hz=3.0, cycle_amplitude=a)
        if ok:
            t.make_episodes(0, 0, DT, plant=task_plant(t, PLANT))
            continue
        with pytest.raises(UserError) as ei:
            t.make_episodes(0, 0, DT, plant=task_plant(t, PLANT))
        msg = str(ei.value)
        assert msg.startswith("task.force_levels: the level 0.2 at its cycle's crest (0.3") and "\n" not in msg
    t = LevelsTask(force_levels=[0.2], duration_s=4.0)
    t.make_episodes(0, 0, DT, plant=task_plant(t, PLANT))


@pytest.mark.parametrize("d, key, what", [
    ({"cycle_hz": -1.0}, "task.cycle_hz", "greater than or equal to 0"),
    ({"cycle_hz": 50.0}, "task.cycle_hz", "less than 50"),
    ({"cycle_hz": "fast"}, "task.cycle_hz", "number"),
    ({"cycle_hz": 3.0, "cycle_amplitude": 1.0}, "task.cycle_amplitude", "less than 1"),
    ({"cycle_hz": 3.0, "cycle_amplitude": -0.1}, "task.cycle_amplitude", "greater than or equal to 0"),
    ({"cycle_amplitude": 0.3}, "task.cycle_amplitude", "needs task.cycle_hz > 0"),
])
def test_bad_cycle_one_line_naming_the_key(d, key, what):
    with pytest.raises(UserError) as ei:
        make_task({"name": "levels", "force_levels": [0.1], "duration_s": 4.0, **d})
    msg = str(ei.value)
    assert msg.startswith(key) and what in msg and "\n" not in msg


def test_cycle_above_the_plant_steps_nyquist_is_refused():
    t = LevelsTask(force_levels=[0.1], duration_s=4.0, cycle_hz=30.0)
    plant = PlantParams.from_dict({**PLANT.to_dict(), "dt_s": 0.02})
    with pytest.raises(UserError, match=r"^task.cycle_hz: must be below the Nyquist frequency "
                                        r"1/\(2 dt\) = 25 Hz"):
        t.check_plant(plant)


@pytest.mark.parametrize("sets", [["task.cycle_amplitude=0.3"], ["task.cycle_hz=50"],
                                  ["task.cycle_hz=3", "task.cycle_amplitude=1.5"]])
def test_cli_bad_cycle_exit_2_no_run(tmp_path, capsys, sets):
    from neuroevo.cli import main

    argv = ["run", str(ROOT / "experiments" / "levels.yaml"), "--set", "task.force_levels=[0.1]",
            "--set", "task.duration_s=8", "--out", str(tmp_path / "r"), "--no-progress"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "task.cycle_" in err and "Traceback" not in err
    assert not (tmp_path / "r").exists()


#: config_hash of experiments/levels.yaml, computed with main at 8cf8a3c, before the cycle keys
LEVELS_HASH_BEFORE = "93f6eb07f5d917e65a47c0b19ece9d2026281376fab8957c851e509973d76379"


def test_config_hash_unchanged_at_defaults():
    y = ROOT / "experiments" / "levels.yaml"
    cfg = load_experiment(y)
    assert config_hash(cfg) == LEVELS_HASH_BEFORE
    # writing the defaults out changes nothing; a cycle does, and an unset amplitude is the 0.5
    assert config_hash(load_experiment(y, {"task.cycle_hz": 0, "task.cycle_amplitude": 0})) \
        == LEVELS_HASH_BEFORE
    over = {"task.force_levels": [0.1], "task.duration_s": 8.0}
    cyc = load_experiment(y, {**over, "task.cycle_hz": 3})
    assert config_hash(cyc) != config_hash(load_experiment(y, over))
    assert config_hash(cyc) == config_hash(load_experiment(y, {**over, "task.cycle_hz": 3,
                                                               "task.cycle_amplitude": 0.5}))
    assert cyc.task.cycle_amplitude == 0.5
