"""Spiking networks, their encoders and genome encodings (see docs/controllers.md).

Quick use::

    import numpy as np, genomes
    enc = genomes.make_encoding("direct", n_inter=16)
    genes = enc.random_genomes(np.random.default_rng(0), 10)   # (10, enc.n_genes)
    net = enc.decode(genes)                                     # NetworkArrays
    run = genomes.run_network(net, np.full((10, 100, net.n_in), 50.0))
"""

import plant  # noqa: F401  (first: plant/__init__ configures numba, plant.jit.configure_numba)

from genomes.network import (  # noqa: F401
    NetworkArrays, NetworkRun, NetworkState, alloc_state, build_network_arrays,
    network_reset, network_substep, or_motor_pulses, run_network,
)
from genomes.encoders import (  # noqa: F401
    command_rates, command_rates_np, draw_encoder_noise, encoder_increments, encoder_step,
)
from genomes.encodings import (  # noqa: F401
    ENCODINGS, CommonDriveEncoding, CommonDriveParams, DirectEncoding, DirectEncodingParams,
    encoding_from_dict, make_encoding,
)
from genomes.mn_noise import NoiseParams, make_mn_noise, noise_key  # noqa: F401
from genomes.io import (  # noqa: F401
    GenomeFileError, GenomeRecord, PopulationRecord, load_genome, load_population,
    save_genome, save_population,
)
