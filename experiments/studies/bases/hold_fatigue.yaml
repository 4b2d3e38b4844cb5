# yaml-language-server: $schema=../../schema.json
#
# The base of the fatigue study (../fatigue.yaml): hold one isometric force level for
# 60 s on the support at 90 deg (the first 2 s unscored), with a constant 0.04 N m
# pressing the limb down so that a 40 % level does not lift it; graded 40-unit pools
# whose desensitization is type-specific, FF >> FR >> S: a unit desensitizes after
# 2.5 x 20 = 50 consecutive APs if S, 0.75 x 20 = 15 if FR, 0.25 x 20 = 5 if FF (the
# seed's 20 for every type by default; recovery stays the seed's); common drive with 8
# interneurons, motoneuron noise 0.5 mV, common noise 0.25 mV in 1-3 Hz; error only
# (the fatigue acts through the force it costs); CMA-ES 16 x 30 generations (what a
# 60 s episode leaves of the time).
name: hold_fatigue
description: Hold one isometric level 60 s on a graded pool with type-specific fatigue; error only.
seed: 1
population: 16
generations: 30
plant: {pool: graded, pool_units: 40, desens_scale_S: 2.5, desens_scale_FR: 0.75,
        desens_scale_FF: 0.25}
encoding:
  name: common_drive
  params: {order: free, n_inter: 8, mn_noise_sigma_mV: 0.5, common_noise_sigma_mV: 0.25,
           common_noise_band_hz: [1.0, 3.0]}
task:
  name: levels
  force_levels: [0.10]
  episodes: 1
  duration_s: 60.0
  level_settle_s: 2.0
  angle_deg: 90.0
  settle_s: 2.0
  load_nm: 0.04
fitness:
  mode: weighted
  effort_mode: metabolic
  weights: {error: 1.0, desens: 0.0, effort: 0.0, pain: 0.1}
algorithm: {name: cmaes, sigma: 0.2, lambda: 16}
checkpoint: {interval: 10, keep: 2}
backend: {name: local}
