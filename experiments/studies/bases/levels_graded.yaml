# yaml-language-server: $schema=../../schema.json
#
# The base of the precision study (../precision.yaml): hold 2, 5, 10 and 20 % of muscle
# 1's maximal isometric force on the support at 90 deg, 3 s each (the first 0.75 s of
# each level unscored), one 12 s episode per evaluation in an order drawn once per run;
# graded pools of 40 units a muscle (Fuglevand et al. 1993 ladder, 100-fold range, the
# seed's type mix); the common-drive encoding (8 interneurons; order set by the study's
# conditions); independent motoneuron noise 0.5 mV (ISI CV about 0.15 at tau_m 20 ms,
# docs/controllers.md) and a weak common drive noise of 0.25 mV in 1-3 Hz; the score is
# the RMS relative force error (each level weighs the same) plus small desensitization
# and metabolic effort terms (the weights of experiments/levels.yaml); CMA-ES,
# 32 samples a generation, 120 generations.
name: levels_graded
description: Isometric levels 2-20 % on a graded 40-unit pool, common drive, noisy motoneurons.
seed: 1
population: 32
generations: 120
plant: {pool: graded, pool_units: 40}
encoding:
  name: common_drive
  params: {order: free, n_inter: 8, mn_noise_sigma_mV: 0.5, common_noise_sigma_mV: 0.25,
           common_noise_band_hz: [1.0, 3.0]}
task:
  name: levels
  force_levels: [0.02, 0.05, 0.10, 0.20]
  episodes: 1
  duration_s: 12.0
  level_settle_s: 0.75
  angle_deg: 90.0
  settle_s: 1.0
fitness:
  mode: weighted
  effort_mode: metabolic
  weights: {error: 1.0, desens: 0.5, effort: 0.01, pain: 0.1}
algorithm: {name: cmaes, sigma: 0.2, lambda: 32}
checkpoint: {interval: 20, keep: 2}
backend: {name: local}
