# expect: unknown_task.yaml:4: task.name: unknown task 'juggle'
name: unknown-task
task:
  name: juggle
