# yaml-language-server: $schema=./schema.json
#
# force_ramp: follow a slowly rising and falling isometric force (the force_ramp probe's task).
#
# Asks: the limb rests on a support at 90 deg (as in levels.yaml); the wanted muscle-1
#   force rises from 0 to 25 % of its maximal isometric force (6.31 N) over 10 s and falls
#   back over 10 s, told to the command neurons as levels.yaml tells a level (level * pi).
#   Scored on the RMS relative force error on the steps whose target is at least 2 % of
#   the maximal force. This is the probe on which the recruitment thresholds of levels
#   controllers are measured (neuroevo analyze --probe force_ramp); trained on directly
#   here. Generational GA (engine numpy), population 40, 60 generations, one 20 s episode,
#   the default direct encoding on the seed pool.
# Takes: well under a minute on 2 cores with a warm numba cache. Measured figures:
#   benchmarks/README.md, "Experiment run times, moved from the YAML headers".
# Expect: best weighted cost falls from about 0.53 at generation 0 to about 0.27 at
#   generation 59 (seed 1: 0.5274 -> 0.2672): a relative force error of 0.26 (26 % RMS
#   off the ramp), little desensitization; the limb stays on its support (contact 20 s).
name: force_ramp
description: Follow an isometric force ramp 0 -> 25 % -> 0 of muscle 1's maximal force; GA.
seed: 1
population: 40
generations: 60
task:
  name: force_ramp
  episodes: 1
  duration_s: 20.0
  angle_deg: 90.0
  peak_fraction: 0.25
  settle_s: 1.0
fitness:
  mode: weighted
  weights: {error: 1.0, desens: 0.5, effort: 0.01, pain: 0.1}
algorithm:
  name: ga
  selection: {name: tournament, size: 3}
  crossover: {name: blend, alpha: 0.5}
  mutation: {name: gaussian, sigma: 0.1, indpb: 0.05}
  cxpb: 0.7
  mutpb: 0.9
  elitism: 2
  engine: numpy
checkpoint: {interval: 10, keep: 3}
output: runs/force_ramp
