# expect: bad_probability.yaml:4: algorithm.cxpb: expected a value <= 1, got 1.5
name: bad-probability
algorithm:
  cxpb: 1.5
  name: ga
