# yaml-language-server: $schema=./schema.json
#
# precision: does evolution find size order when precision over many force levels is
#   what is scored?  (issue 21; docs/science.md, "The registered studies")
#
# Theories:
#   Senn et al. 1997 (Biol Cybern 76:11) and Harris 2008: size order minimises the
#     expected force error (maximises the information of the pool's code), most at low
#     force.
#   Dideriksen, Negro & Farina 2013 (J Physiol 591:6139): evolution finds no size order
#     unless size is tied to excitability, and a random order does as well.
# Design: bases/levels_graded.yaml (isometric levels 2, 5, 10, 20 % of the maximal force,
#   error relative to the level; graded 40-unit pools; motoneuron noise 0.5 mV, common
#   noise 0.25 mV in 1-3 Hz; CMA-ES 32 x 120 generations).  Two conditions: the
#   common-drive encoding with a free threshold per motoneuron (`free`: any order can
#   evolve) and with thresholds theta0 (P_i / P_min)^beta (`sized`: the order is one gene
#   per muscle, beta > 0 size order).  16 seeds each (32 runs).  Every run's champion is
#   measured on the force_ramp probe (0 -> 25 % of the maximal force over 10 s) and given
#   Dideriksen's test with 20 random reassignments and the size-ordered one.
# Pilots (run before this file was committed, not part of the study; seed 1, population
#   40, 100 generations, 2 episodes of 16 s, noise 2.0 / 0.5 mV; the free encoding):
#   CMA-ES reached a relative error of 0.294 (GA 0.317); on the force_ramp probe tau_b
#   of muscle 1 was 0.08 (GA 0.23, the exact null's 97.5th percentile 0.215); 10 random
#   reassignments raised the cost by 0.1-0.6 and the size-ordered one by 0.49 (GA 0.31).
#   So: CMA-ES; a 12 s episode (3 s a level) to fit the time; the smallest effects of
#   interest are 0.1 in tau_b and beta (a small effect by Kendall's tau) and 0.02 in cost
#   (7 % of the pilot's cost).  The weights of desens and effort are levels.yaml's and
#   were not tuned.
# No baseline: the hand-wired size-principle controller (neuroevo baseline) is written for
#   the direct encoding and tuned on the angle ramp; the order statistics' response to a
#   size-ordered common drive is pinned by tests (hand-built beta > 0 genomes).
# Budget: <= 60 min on 2 cores (issue 21); the measured time is written below after the
#   run, in a separate commit.
# Took (added after the run, with the results; nothing above changed): 75 min wall
#   (4497 s, 2 Dask workers) on a 2-core AMD EPYC shared with four other sessions' test
#   runs (load average 6-12); its last round, at load 4, took 81-83 s a run, so about
#   25 min for the 32 runs on a quiet machine (estimated, not measured: benchmarks/README.md).
# Re-run on a quiet machine (load 1.1-2.3) from tree 391f6df, fresh numba cache: 12 min
#   wall (701 s; median run 40 s), with study.json, study.md, the champions and the
#   conditions byte-identical to the committed ones and study.csv equal in every column it
#   has (the newer tree adds 8 per-level substitution columns).
name: precision
description: Size order under precision over force levels 2-20 %, graded pools, free vs sized common drive.
base: bases/levels_graded.yaml
conditions:
  free: {encoding.params.order: free}
  sized: {encoding.params.order: sized}
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]
reference: free
probe: force_ramp
permutations: 20
predictions:
  seeds: 16
  alpha: 0.05
  correction: holm
  hypotheses:
    - id: P1_size_order_free
      theory: "Senn et al. 1997; Harris 2008"
      statement: "free common-drive controllers recruit muscle 1 in size order on the force ramp (tau_b > 0)"
      statistic: probe_muscle1_tau_b
      test: wilcoxon
      condition: free
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: P2_size_order_gene
      theory: "Senn et al. 1997; Harris 2008"
      statement: "sized controllers evolve beta > 0 for muscle 1 (thresholds rising with size)"
      statistic: beta_muscle1
      test: wilcoxon
      condition: sized
      value: 0.0
      direction: greater
      sesoi: 0.1
    - id: P3_assignment_matters
      theory: "Senn et al. 1997 against Dideriksen et al. 2013 (a random order does as well)"
      statement: "random reassignments of the free champions' motoneurons raise the cost (median delta > 0)"
      statistic: perm_random_delta_median
      test: wilcoxon
      condition: free
      value: 0.0
      direction: greater
      sesoi: 0.02
    - id: P4_size_order_beats_random
      theory: "Senn et al. 1997; Harris 2008 (against Dideriksen et al. 2013: no difference)"
      statement: "the size-ordered reassignment of a free champion costs less than the median random one"
      statistic: perm_size_minus_random
      test: wilcoxon
      condition: free
      value: 0.0
      direction: less
      sesoi: 0.02
