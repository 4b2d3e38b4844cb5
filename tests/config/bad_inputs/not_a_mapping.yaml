# expect: not_a_mapping.yaml:1: (top level): expected a mapping of keys, got list
- population: 6
- generations: 2
