# yaml-language-server: $schema=../../schema.json
#
# The base of the energy study (../energy.yaml): hold 10 % of muscle 1's maximal force
# isometrically on the support at 90 deg for 8 s (the first second unscored), one
# episode; graded 40-unit pools; the metabolic effort mode (a pulse costs its unit's C0
# times its type's heat rate: S 25, FR 89, FF 153 W/kg, Umberger et al. 2003) with the
# study's weight; common drive with 8 interneurons, motoneuron noise 0.5 mV, common
# noise 0.25 mV in 1-3 Hz; CMA-ES 32 x 120 generations.  The study's cyclic conditions
# make the target a 3 Hz sine of the same mean (task.cycle_hz, task.cycle_amplitude).
name: levels_energy
description: Hold 10 % isometrically 8 s on a graded 40-unit pool; metabolic effort.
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
  force_levels: [0.10]
  episodes: 1
  duration_s: 8.0
  level_settle_s: 1.0
  angle_deg: 90.0
  settle_s: 1.0
fitness:
  mode: weighted
  effort_mode: metabolic
  weights: {error: 1.0, desens: 0.0, effort: 1.0, pain: 0.1}
algorithm: {name: cmaes, sigma: 0.2, lambda: 32}
checkpoint: {interval: 20, keep: 2}
backend: {name: local}
