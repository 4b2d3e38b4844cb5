"""Simulation: tasks and their episodes, the fused closed-loop kernel (network + plant), evaluation, episode traces."""
