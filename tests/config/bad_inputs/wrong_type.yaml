# expect: wrong_type.yaml:3: generations: expected an integer, got 'ten'
name: wrong-type
generations: ten
