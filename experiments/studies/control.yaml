# yaml-language-server: $schema=./schema.json
#
# control: where the literature predicts no size order, does the same analysis give the
#   null?  (issue 21; docs/science.md)  A pipeline that manufactured order would show it
#   here.
#
# Expectation: on the seed's pool (5 S, 2 FR, 1 FF a muscle, sizes tied within a type)
#   in a 3 s hold at one force level with penalties that treat every type alike, no
#   theory predicts size order (docs/science.md: the first study found none, as
#   Dideriksen et al. 2013 and the size principle's theories expect there).  Each
#   hypothesis below is stated as the order the pipeline could manufacture; the
#   registered expectation of C1-C4 is "not supported"; C5 (the shuffle loss) was
#   supported in the first study (the evolved assignment beat every random one), so it
#   is expected supported, against the issue's "no shuffle loss".
# Design: bases/recruitment_hold.yaml (the first study's 3 s hold at 90 deg against 0.3
#   of muscle 1's maximal torque; GA 40 x 500 generations; no noise), with the seed's
#   desensitization penalty at its default weight 0.5 (uniform over types).
#   Conditions: the direct encoding (the first study's) and the common drive, free and
#   sized.  16 seeds each (48 runs), the ramp probe, Dideriksen's test with 20 random
#   reassignments.  No pilot: every setting is the first study's `desens` condition.
#   Smallest effects of interest: 0.1 in tau_b and beta, 0.02 in cost.
# Budget: <= 60 min on 2 cores (issue 21); the measured time is written below after the
#   run, in a separate commit.
# Took (added after the run, with the results; nothing above changed): 20 min wall
#   (1219 s, 2 Dask workers, 8 % of it outside the runs) on the 2-core AMD EPYC at a load
#   average of 3-7 from other sessions' jobs (benchmarks/README.md).
name: control
description: The seed pool's 30 % hold with uniform costs, where no size order is predicted.
base: bases/recruitment_hold.yaml
conditions:
  direct: {fitness.weights.desens: 0.5}
  free: {fitness.weights.desens: 0.5, encoding.name: common_drive, encoding.params.order: free}
  sized: {fitness.weights.desens: 0.5, encoding.name: common_drive, encoding.params.order: sized}
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
reference: direct
probe: ramp
baselines: [size-principle]
permutations: 20
predictions:
  seeds: 16
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: C1_order_direct
      theory: "control (expected: not supported)"
      statement: "direct-encoding controllers recruit muscle 1 in size order on the ramp probe (tau_b > 0)"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: direct
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: C2_order_free
      theory: "control (expected: not supported)"
      statement: "free common-drive controllers recruit muscle 1 in size order on the ramp probe"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: free
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: C3_order_gene
      theory: "control (expected: not supported)"
      statement: "sized controllers evolve beta > 0 for muscle 1"
      statistic: beta_muscle1
      test: wilcoxon
      condition: sized
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: C4_size_order_beats_random
      theory: "control (expected: not supported; Dideriksen et al. 2013)"
      statement: "the size-ordered reassignment of a direct champion costs less than the median random one"
      statistic: perm_size_minus_random
      test: wilcoxon
      condition: direct
      value: 0.0
      direction: less
      sesoi: 0.02
    - id: C5_assignment_matters
      theory: "Dideriksen et al. 2013 (no shuffle loss: the issue's expectation); the first study found the opposite"
      statement: "random reassignments of the direct champions' motoneurons raise the cost (median delta > 0)"
      statistic: perm_random_delta_median
      test: wilcoxon
      condition: direct
      value: 0.0
      direction: greater
      sesoi: 0.02
