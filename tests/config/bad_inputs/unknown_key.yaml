# expect: unknown_key.yaml:5: algorithm.mutaton: unknown key 'mutaton'
name: unknown-key
algorithm:
  name: ga
  mutaton: {name: gaussian}
