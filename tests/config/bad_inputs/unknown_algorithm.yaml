# expect: unknown_algorithm.yaml:4: algorithm.name: unknown algorithm 'pso'
name: unknown-algorithm
algorithm:
  name: pso
