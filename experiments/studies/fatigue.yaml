# yaml-language-server: $schema=./schema.json
#
# fatigue: long isometric holds at 10 % and 40 % of the maximal force with type-specific
#   fatigue (FF >> FR >> S): size order? rotation?  (issue 21; docs/science.md)
#
# Theories:
#   Potvin & Fuglevand 2017: a 180-fold range of fatigue rates
#     across the pool; fatigue-resistant small units first (size order).
#   Westgaard & De Luca 1999 (J Neurophysiol; 10-min trapezius holds) and Fallentin et
#     al. 1993: rotation and substitution of units in long low-level
#     holds (10 %), not at 40 %.
# Design: bases/hold_fatigue.yaml (one 60 s isometric hold; type-specific
#   desensitization S 50, FR 15, FF 5 consecutive APs; graded 40-unit pools; noise
#   0.5 / 0.25 mV; CMA-ES 16 x 30; error only).  Conditions: level 10 % or 40 %, each
#   with the free and the sized common drive.  16 seeds each (64 runs).  Statistics:
#   muscle 1's switches and substitutions per s on the run's own 60 s hold (after the
#   first 2 s), and tau_b / beta on the force_ramp probe (0 -> 25 %: inside the trained
#   range for the 10 % holds only, so the 40 % probe figures are reported, not tested).
#   Westgaard & De Luca saw rotation only after minutes; 60 s is the issue's floor, and
#   what the time allows: a null on rotation here says nothing of 10-minute holds.
# Pilot (before this file was committed; seed 101, 10 %, free, CMA-ES 16 x 40): the
#   champion's relative force error fell from 0.165 to 0.122 (limb on its support all
#   60 s, no desensitization left in the champion, metabolic effort 0.089); 5.3 min on
#   one thread of a loaded machine (load average 6), so 30 generations to fit the time:
#   evolution is short here, and the report says so.
#   Smallest effects of interest: 0.1 switches/s, 0.05 substitutions/s, 0.1 in tau_b and
#   beta.
# No baseline: the hand-wired size-principle controller (neuroevo baseline) is written for
#   the direct encoding and tuned on the angle ramp; the order statistics' response to a
#   size-ordered common drive is pinned by tests (hand-built beta > 0 genomes).
# Budget: <= 60 min on 2 cores (issue 21); the measured time is written below after the
#   run, in a separate commit.
# Took (added after the run, with the results; nothing above changed): 16 min wall
#   (955 s, 2 Dask workers) on the 2-core AMD EPYC at a load average of 2-2.6
#   (benchmarks/README.md).
name: fatigue
description: 60 s isometric holds at 10 % and 40 %, type-specific fatigue FF >> FR >> S; free vs sized.
base: bases/hold_fatigue.yaml
conditions:
  l10_free: {task.force_levels: [0.10], encoding.params.order: free}
  l40_free: {task.force_levels: [0.40], encoding.params.order: free}
  l10_sized: {task.force_levels: [0.10], encoding.params.order: sized}
  l40_sized: {task.force_levels: [0.40], encoding.params.order: sized}
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
reference: l10_free
probe: force_ramp
predictions:
  seeds: 16
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: F1_rotation_free
      theory: "Westgaard & De Luca 1999; Fallentin et al. 1993"
      statement: "muscle 1's units switch on and off more often in the 10 % hold than in the 40 % hold (free)"
      statistic: task_muscle1_switches_per_s
      test: mannwhitney
      conditions: [l10_free, l40_free]
      direction: greater
      sesoi: 0.1
    - id: F1_rotation_sized
      theory: "Westgaard & De Luca 1999; Fallentin et al. 1993"
      statement: "as F1_rotation_free, sized common drive"
      statistic: task_muscle1_switches_per_s
      test: mannwhitney
      conditions: [l10_sized, l40_sized]
      direction: greater
      sesoi: 0.1
    - id: F2_substitution_free
      theory: "Westgaard & De Luca 1999"
      statement: "more substitutions (a unit falling silent while another starts) per s at 10 % than at 40 % (free)"
      statistic: task_muscle1_substitutions_per_s
      test: mannwhitney
      conditions: [l10_free, l40_free]
      direction: greater
      sesoi: 0.05
    - id: F3_size_order_free
      theory: "Potvin & Fuglevand 2017"
      statement: "free controllers evolved on the 10 % hold recruit muscle 1 in size order on the force ramp"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: l10_free
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: F3_size_order_sized
      theory: "Potvin & Fuglevand 2017"
      statement: "sized controllers evolved on the 10 % hold evolve beta > 0 for muscle 1"
      statistic: beta_muscle1
      test: wilcoxon
      condition: l10_sized
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: F4_size_order_gene_40
      theory: "Potvin & Fuglevand 2017"
      statement: "sized controllers evolved on the 40 % hold evolve beta > 0 for muscle 1"
      statistic: beta_muscle1
      test: wilcoxon
      condition: l40_sized
      value: 0.0
      direction: greater
      sesoi: 0.1
