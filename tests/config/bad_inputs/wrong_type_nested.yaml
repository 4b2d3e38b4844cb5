# expect: wrong_type_nested.yaml:5: task.duration_s: expected a number, got 'long'
name: wrong-type-nested
task:
  name: hold
  duration_s: long
