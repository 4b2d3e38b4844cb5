# expect: nsga2_without_objectives.yaml:3: algorithm.name: nsga2 needs fitness.mode multiobjective
name: nsga2-weighted
algorithm: {name: nsga2}
population: 8
