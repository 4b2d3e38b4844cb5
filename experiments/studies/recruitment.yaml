# yaml-language-server: $schema=./schema.json
#
# recruitment: which recruitment strategies appear under which pressures?
#   (docs/science.md: the question, the anchors, the method and the result)
#
# Base: bases/recruitment_hold.yaml, a 3 s hold at 90 deg against a sustained
#   load (0.3 of muscle 1's maximal torque; with the weight about 0.55 of it).
# Conditions (fitness terms added to the RMS angle error; everything else fixed):
#   error_only     the error alone (the reference)
#   desens         + 0.5 x desensitization integral (the seed's default weight)
#   energy         + 0.05 x effort, effort_mode energy (each pulse costs its unit's size)
#   steadiness     + 0.1 x force CV after the settling window (Senn et al. 1997)
#   desens_energy  + both the desensitization and the energy terms
#   The weights were fixed before the study from one pilot (error-only champion,
#   seed 1, 200 generations: error 0.0142 rad, desens 0.108, energy effort 0.526,
#   force CV 0.173), so that each added term is of the order of the error there
#   (3.8x, 1.9x, 1.2x); they were not changed after seeing any result.
# Seeds 1-8 per condition (40 runs); every run's best and generation 0's best are
#   measured on the fixed `ramp` probe (neuroevo.analysis.analyze.PROBES); the
#   size-principle reference controller is measured on the same probe.
# Run: neuroevo study run experiments/studies/recruitment.yaml --out /work/study_out
#        --backend dask --workers 2 --progress
# Takes: (filled in from the measured run below)
# Result: (filled in from study.json below)
name: recruitment
description: Recruitment under five fitness pressures, sustained-load hold, 8 seeds each.
base: bases/recruitment_hold.yaml
conditions:
  error_only: {}
  desens: {fitness.weights.desens: 0.5}
  energy: {fitness.effort_mode: energy, fitness.weights.effort: 0.05}
  steadiness: {fitness.weights.steadiness: 0.1}
  desens_energy: {fitness.weights.desens: 0.5, fitness.effort_mode: energy,
                  fitness.weights.effort: 0.05}
seeds: [1, 2, 3, 4, 5, 6, 7, 8]
reference: error_only
probe: ramp
baselines: [size-principle]
