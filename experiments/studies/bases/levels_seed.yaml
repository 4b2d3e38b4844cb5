# yaml-language-server: $schema=../../schema.json
#
# The base of the seed-hypothesis study (../seed_hypothesis.yaml): isometric levels of
# 5, 10 and 20 % of muscle 1's maximal force, 3 s each (the first 0.75 s unscored), one
# 9 s episode per evaluation; otherwise as bases/levels_graded.yaml (graded 40-unit
# pools, common drive with 8 interneurons, motoneuron noise 0.5 mV, common noise 0.25
# mV in 1-3 Hz, CMA-ES 32 x 80 generations).  Error only; the study's conditions add
# the seed's desensitization penalty or not.
name: levels_seed
description: Isometric levels 5-20 % on a graded 40-unit pool, common drive; error only.
seed: 1
population: 32
generations: 80
plant: {pool: graded, pool_units: 40}
encoding:
  name: common_drive
  params: {order: free, n_inter: 8, mn_noise_sigma_mV: 0.5, common_noise_sigma_mV: 0.25,
           common_noise_band_hz: [1.0, 3.0]}
task:
  name: levels
  force_levels: [0.05, 0.10, 0.20]
  episodes: 1
  duration_s: 9.0
  level_settle_s: 0.75
  angle_deg: 90.0
  settle_s: 1.0
fitness:
  mode: weighted
  effort_mode: metabolic
  weights: {error: 1.0, desens: 0.0, effort: 0.0, pain: 0.1}
algorithm: {name: cmaes, sigma: 0.2, lambda: 32}
checkpoint: {interval: 20, keep: 2}
backend: {name: local}
