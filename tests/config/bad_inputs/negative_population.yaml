# expect: negative_population.yaml:3: population: expected a value >= 2, got -6
name: negative-population
population: -6
