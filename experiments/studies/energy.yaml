# yaml-language-server: $schema=./schema.json
#
# energy: slow units first in slow isometric tasks, fast units first in fast cyclic ones?
#   (issue 21; docs/science.md)
#
# Theory: Lai, Biewener & Wakeling 2018: under a metabolic cost, slow (S) units pay in
#   slow isometric tasks and fast units in fast cyclic ones, so the recruitment order
#   should follow the task.
# Design: bases/levels_energy.yaml (a 10 % isometric level for 8 s; graded 40-unit
#   pools; the metabolic effort mode, weight 1.0; noise 0.5 / 0.25 mV; CMA-ES
#   32 x 120).  Conditions: the constant level (`slow_*`) or a 3 Hz sine of the same
#   mean, 10 % +- 5 % (`cyclic_*`: task.cycle_hz 3, task.cycle_amplitude 0.5), each with
#   the free and the sized common drive.  16 seeds each (64 runs).  Statistics: tau_b of
#   muscle 1 on the force_ramp probe (the order on a slowly rising force), beta (sized),
#   and the share of muscle 1's pulses fired by FF units on the run's own task.
#   The issue names the task x tau_b interaction: with two tasks it is the task's effect
#   on tau_b, tested within each variant.
# Pilot (before this file was committed; seed 101, the slow task, free, error only,
#   CMA-ES 32 x 120): the champion's relative force error 0.094 (from 0.191), its
#   metabolic effort 0.092, no desensitization; 5.2 min on one thread of a loaded
#   machine.  The weight 1.0 (0.094 / 0.092 = 1.02, rounded) makes the effort of that error-only champion equal to its error (the first
#   study's rule), the same weight for both tasks; not changed after.  Smallest effects
#   of interest: 0.1 in tau_b and beta, 0.05 in the FF pulse share.
# No baseline: the hand-wired size-principle controller (neuroevo baseline) is written for
#   the direct encoding and tuned on the angle ramp; the order statistics' response to a
#   size-ordered common drive is pinned by tests (hand-built beta > 0 genomes).
# Budget: <= 60 min on 2 cores (issue 21); the measured time is written below after the
#   run, in a separate commit.
# Took (added after the run, with the results; nothing above changed): 36 min wall
#   (2133 s, 2 Dask workers; median run 67 s) on the 2-core AMD EPYC at a load average
#   of 3-3.5 (another session's work beside it; benchmarks/README.md).  Run from tree
#   54aed1e (this file and its base unchanged since c2dff22; the cyclic levels keys
#   came after the registration commit).
name: energy
description: Metabolic cost, slow 10 % level against a 3 Hz cyclic force of the same mean; free vs sized.
base: bases/levels_energy.yaml
conditions:
  slow_free: {encoding.params.order: free}
  cyclic_free: {encoding.params.order: free, task.cycle_hz: 3.0, task.cycle_amplitude: 0.5}
  slow_sized: {encoding.params.order: sized}
  cyclic_sized: {encoding.params.order: sized, task.cycle_hz: 3.0, task.cycle_amplitude: 0.5}
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
reference: slow_free
probe: force_ramp
predictions:
  seeds: 16
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: E1_slow_size_order
      theory: "Lai, Biewener & Wakeling 2018"
      statement: "free controllers of the slow task recruit muscle 1 in size order (S first) on the force ramp"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: slow_free
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: E2_cyclic_fast_first
      theory: "Lai, Biewener & Wakeling 2018"
      statement: "free controllers of the cyclic task recruit muscle 1 fast first (tau_b < 0)"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: cyclic_free
      value: 0.0
      direction: less
      sesoi: 0.1
    - id: E3_task_effect_free
      theory: "Lai, Biewener & Wakeling 2018 (the task x order interaction)"
      statement: "tau_b of muscle 1 is higher after evolution on the slow task than on the cyclic one (free)"
      statistic: probe_muscle1_tau_b
      test: mannwhitney
      conditions: [slow_free, cyclic_free]
      direction: greater
      sesoi: 0.1
    - id: E3_task_effect_sized
      theory: "Lai, Biewener & Wakeling 2018 (the task x order interaction)"
      statement: "beta of muscle 1 is higher after evolution on the slow task than on the cyclic one (sized)"
      statistic: beta_muscle1
      test: mannwhitney
      conditions: [slow_sized, cyclic_sized]
      direction: greater
      sesoi: 0.1
    - id: E4_fast_units_cyclic
      theory: "Lai, Biewener & Wakeling 2018"
      statement: "FF units fire a larger share of muscle 1's pulses in the cyclic task than in the slow one (free)"
      statistic: task_muscle1_pulse_share_FF
      test: mannwhitney
      conditions: [cyclic_free, slow_free]
      direction: greater
      sesoi: 0.05
