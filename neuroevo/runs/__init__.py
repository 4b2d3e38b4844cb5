"""Run folders: starting and resuming runs, checkpoints, the MCAP run log, replay of a run's genomes."""
