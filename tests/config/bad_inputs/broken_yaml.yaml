# expect: broken_yaml.yaml:4: invalid YAML
name: broken
population: 6
  generations: 3
