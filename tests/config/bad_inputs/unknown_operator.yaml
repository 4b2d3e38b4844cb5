# expect: unknown_operator.yaml:6: algorithm.mutation.name: unknown operator 'gausian' (expected one of: gaussian, polynomial_bounded)
name: unknown-operator
algorithm:
  name: ga
  mutation:
    name: gausian
    sigma: 0.1
