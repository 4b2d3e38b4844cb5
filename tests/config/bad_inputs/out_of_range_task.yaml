# expect: out_of_range_task.yaml:5: task.target_deg: expected a value <= 179
name: out-of-range-task
task:
  name: hold
  target_deg: 200
