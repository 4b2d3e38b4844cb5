# yaml-language-server: $schema=./schema.json
#
# seed_hypothesis: does the seed's desensitization penalty make evolved controllers recruit
#   more units at lower rates instead of "bashing" a few?  (issue 21; docs/science.md)
#
# Theory: the seed (../../shared seed text, summarised in docs/model.md): end-plate
#   desensitization is triggered by volleys of 10-20 APs at about 100 APs/s, so a
#   controller penalised for it should spread the force over more units at lower rates.
#   That can only show where not every unit is needed: levels of 5, 10 and 20 % of the
#   maximal force.
# Design: bases/levels_seed.yaml (isometric levels 5, 10, 20 %, 3 s each, one 9 s
#   episode; graded 40-unit pools; motoneuron noise 0.5 mV, common noise 0.25 mV;
#   CMA-ES 32 x 80 generations; error only).  Conditions: the penalty on (`pen_*`:
#   fitness.weights.desens 170) or off (`nopen_*`), each with the free and the
#   sized common drive.  16 seeds each (64 runs).  Statistics, at each level, on the
#   run's own task episode (the scored window of each level): the number of active
#   units of muscle 1 (at least 2 pulses in the window) and their mean rate (peak rate
#   reported beside them); one-sided Mann-Whitney U, penalty against none, Holm over
#   the 12 hypotheses.
# Pilot (before this file was committed; seed 101, the free encoding, error only,
#   CMA-ES 32 x 120, 4 s levels in a 12 s episode, first second unscored: the design
#   before the time budget cut it to 80 generations and 3 s levels): the champion's
#   relative force error 0.190, its desensitization integral 0.00114, metabolic effort
#   0.121; 6.3 min for the run on one thread of a loaded machine (load average 6).
#   The penalty's weight 170 (0.190 / 0.00114 = 167, rounded) makes the penalty of that error-only champion equal
#   to its error (the rule of the first study: each added term of the order of the
#   error); it was not changed after.  Smallest effects of interest: 1 unit, 2 Hz.
# No baseline: the hand-wired size-principle controller (neuroevo baseline) is written for
#   the direct encoding and tuned on the angle ramp; the order statistics' response to a
#   size-ordered common drive is pinned by tests (hand-built beta > 0 genomes).
# Budget: <= 60 min on 2 cores (issue 21); the measured time is written below after the
#   run, in a separate commit.
# Took (added after the run, with the results; nothing above changed): 17 min wall
#   (1005 s, 2 Dask workers) on the 2-core AMD EPYC at a load average of 2.5-3
#   (benchmarks/README.md).
name: seed_hypothesis
description: The seed's desensitization penalty on or off; active units and rates at levels 5-20 %.
base: bases/levels_seed.yaml
conditions:
  pen_free: {encoding.params.order: free, fitness.weights.desens: 170.0}
  nopen_free: {encoding.params.order: free}
  pen_sized: {encoding.params.order: sized, fitness.weights.desens: 170.0}
  nopen_sized: {encoding.params.order: sized}
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
reference: nopen_free
probe: force_ramp
predictions:
  seeds: 16
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: S_units_L5_free
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, more units of muscle 1 are active at the 5 % level (free)"
      statistic: task_muscle1_level5_active_units
      test: mannwhitney
      conditions: [pen_free, nopen_free]
      direction: greater
      sesoi: 1.0
    - id: S_rate_L5_free
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, the active units of muscle 1 fire at lower mean rates at the 5 % level (free)"
      statistic: task_muscle1_level5_rate_mean_Hz
      test: mannwhitney
      conditions: [pen_free, nopen_free]
      direction: less
      sesoi: 2.0
    - id: S_units_L10_free
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, more units of muscle 1 are active at the 10 % level (free)"
      statistic: task_muscle1_level10_active_units
      test: mannwhitney
      conditions: [pen_free, nopen_free]
      direction: greater
      sesoi: 1.0
    - id: S_rate_L10_free
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, the active units of muscle 1 fire at lower mean rates at the 10 % level (free)"
      statistic: task_muscle1_level10_rate_mean_Hz
      test: mannwhitney
      conditions: [pen_free, nopen_free]
      direction: less
      sesoi: 2.0
    - id: S_units_L20_free
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, more units of muscle 1 are active at the 20 % level (free)"
      statistic: task_muscle1_level20_active_units
      test: mannwhitney
      conditions: [pen_free, nopen_free]
      direction: greater
      sesoi: 1.0
    - id: S_rate_L20_free
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, the active units of muscle 1 fire at lower mean rates at the 20 % level (free)"
      statistic: task_muscle1_level20_rate_mean_Hz
      test: mannwhitney
      conditions: [pen_free, nopen_free]
      direction: less
      sesoi: 2.0
    - id: S_units_L5_sized
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, more units of muscle 1 are active at the 5 % level (sized)"
      statistic: task_muscle1_level5_active_units
      test: mannwhitney
      conditions: [pen_sized, nopen_sized]
      direction: greater
      sesoi: 1.0
    - id: S_rate_L5_sized
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, the active units of muscle 1 fire at lower mean rates at the 5 % level (sized)"
      statistic: task_muscle1_level5_rate_mean_Hz
      test: mannwhitney
      conditions: [pen_sized, nopen_sized]
      direction: less
      sesoi: 2.0
    - id: S_units_L10_sized
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, more units of muscle 1 are active at the 10 % level (sized)"
      statistic: task_muscle1_level10_active_units
      test: mannwhitney
      conditions: [pen_sized, nopen_sized]
      direction: greater
      sesoi: 1.0
    - id: S_rate_L10_sized
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, the active units of muscle 1 fire at lower mean rates at the 10 % level (sized)"
      statistic: task_muscle1_level10_rate_mean_Hz
      test: mannwhitney
      conditions: [pen_sized, nopen_sized]
      direction: less
      sesoi: 2.0
    - id: S_units_L20_sized
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, more units of muscle 1 are active at the 20 % level (sized)"
      statistic: task_muscle1_level20_active_units
      test: mannwhitney
      conditions: [pen_sized, nopen_sized]
      direction: greater
      sesoi: 1.0
    - id: S_rate_L20_sized
      theory: "the seed (desensitization forces recruitment of more units at lower rates)"
      statement: "with the penalty, the active units of muscle 1 fire at lower mean rates at the 20 % level (sized)"
      statistic: task_muscle1_level20_rate_mean_Hz
      test: mannwhitney
      conditions: [pen_sized, nopen_sized]
      direction: less
      sesoi: 2.0
