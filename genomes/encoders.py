"""Rate-to-pulse encoders of the network's input neurons, and the command code.

Input neurons (the 13 sensory channels of ``plant.layout.SENSOR_NAMES`` then
the command population) are deterministic pulse generators: a phase
accumulator (integrate-to-threshold) per neuron,

    phase += rate * dt_n * (1 + noise);   spike when phase >= 1, then phase -= 1

so the pulse count over any window equals rate * window to within one pulse.
At most one pulse per sub-step: the rate saturates at 1/dt_n (the phase is
capped at 1 after a pulse, so it cannot build up a debt).

Noise (optional) is a relative rate perturbation held for one plant step,
pre-drawn in Python (:func:`draw_encoder_noise`) from
``numpy.random.SeedSequence([seed, generation, global_individual_index,
episode, ENCODER_NOISE_STREAM])``; kernels draw nothing.

The command population codes the target angle [rad] with Gaussian tuning
curves over [0, pi] (a place code): rate_c = base + rate_max
exp(-(target - centre_c)^2 / (2 width^2)).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "ENCODER_NOISE_STREAM",
    "encoder_step",
    "command_rates",
    "command_rates_np",
    "encoder_increments",
    "draw_encoder_noise",
]

#: last word of the SeedSequence key of the encoder-noise stream (tells it
#: apart from any other stream keyed by the same (seed, generation, index, episode)).
ENCODER_NOISE_STREAM = 0x656E63  # "enc"


@njit(cache=True, error_model="numpy")
def encoder_step(phase, inc):
    """One sub-step of one encoder: returns ``(phase, fired)``.

    ``phase`` [cycles] in [0, 1]; ``inc`` = rate * dt_n (>= 0) [cycles].
    Fires when the phase reaches 1 and keeps the remainder; saturated
    (rate >= 1/dt_n) it fires every sub-step with the phase capped at 1.
    """
    p = phase + inc
    fired = 0
    if p >= 1.0:
        fired = 1
        p -= 1.0
        if p > 1.0:
            p = 1.0
    return p, fired


@njit(cache=True, error_model="numpy", inline="always")
def command_rates(target, centers, width, rate_max, rate_base, out):
    """Fill ``out`` ``(n_cmd,)`` with the command neurons' rates [Hz].

    ``target`` [rad]; ``centers`` ``(n_cmd,)`` preferred angles [rad];
    ``width`` tuning s.d. [rad] (> 0); ``rate_max``, ``rate_base`` [Hz].
    """
    inv = 1.0 / width
    for c in range(centers.shape[0]):
        z = (target - centers[c]) * inv
        out[c] = rate_base + rate_max * np.exp(-0.5 * z * z)


def command_rates_np(target, centers, width, rate_max, rate_base):
    """NumPy twin of :func:`command_rates`: ``target`` any shape -> ``shape + (n_cmd,)`` [Hz]."""
    t = np.asarray(target, dtype=np.float64)[..., None]
    z = (t - np.asarray(centers)) / width
    return rate_base + rate_max * np.exp(-0.5 * z * z)


@njit(cache=True, error_model="numpy", inline="always")
def encoder_increments(sens, cmd, dt_n, noise, inc):
    """Fill ``inc`` ``(n_sens + n_cmd,)`` with per-sub-step phase increments.

    ``sens``: ``(n_sens,)`` afferent rates [Hz] (the plant's ``sens`` row);
    ``cmd``: ``(n_cmd,)`` command rates [Hz]; ``dt_n`` [s]; ``noise``:
    ``(n_sens + n_cmd,)`` relative rate perturbation for this plant step
    (zeros for none).  Negative effective rates are floored at 0.
    """
    ns = sens.shape[0]
    for j in range(ns):
        r = sens[j] * (1.0 + noise[j])
        inc[j] = r * dt_n if r > 0.0 else 0.0
    for c in range(cmd.shape[0]):
        r = cmd[c] * (1.0 + noise[ns + c])
        inc[ns + c] = r * dt_n if r > 0.0 else 0.0


def draw_encoder_noise(seed: int, generation: int, global_index: int, episode: int,
                       n_steps: int, n_in: int, sigma: float) -> np.ndarray:
    """Pre-drawn encoder noise ``(n_steps, n_in)`` float64: ``sigma * N(0, 1)``.

    One value per plant step and input neuron (relative rate perturbation,
    dimensionless).  The stream is keyed by
    ``SeedSequence([seed, generation, global_index, episode, ENCODER_NOISE_STREAM])``,
    so it does not depend on batch split or thread count.  ``sigma == 0``
    gives exact zeros.
    """
    if sigma == 0.0:
        return np.zeros((n_steps, n_in))
    ss = np.random.SeedSequence([int(seed), int(generation), int(global_index),
                                 int(episode), ENCODER_NOISE_STREAM])
    rng = np.random.Generator(np.random.PCG64(ss))
    return sigma * rng.standard_normal((n_steps, n_in))
