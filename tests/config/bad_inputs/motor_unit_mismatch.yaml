# expect: motor_unit_mismatch.yaml:6: encoding.params.n_mu: must equal the plant's motor units (16
name: motor-unit-mismatch
encoding:
  name: direct
  params:
    n_mu: 10
