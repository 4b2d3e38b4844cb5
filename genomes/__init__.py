"""Spiking networks, their encoders and genome encodings (see docs/controllers.md)."""

from genomes.network import (  # noqa: F401
    NetworkArrays, NetworkRun, NetworkState, alloc_state, build_network_arrays,
    network_reset, network_substep, or_motor_pulses, run_network,
)
