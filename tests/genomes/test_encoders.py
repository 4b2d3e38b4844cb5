"""Rate-to-pulse encoders and the command population code."""

import numpy as np
import pytest
from numba import njit

from genomes.encoders import (command_rates, command_rates_np, draw_encoder_noise,
                              encoder_increments, encoder_step)


@njit(cache=False)
def _count(rate, dt, n, phase0):
    p, c = phase0, 0
    for _ in range(n):
        p, f = encoder_step(p, rate * dt)
        c += f
    return c


@pytest.mark.parametrize("rate", [0.0, 0.3, 7.0, 33.3, 100.0, 250.0, 617.0, 999.0])
@pytest.mark.parametrize("window_ms", [50, 137, 1000, 5000])
@pytest.mark.parametrize("phase0", [0.0, 0.5, 0.999])
def test_counts_within_one_pulse_of_rate_times_window(rate, window_ms, phase0):
    n = _count(rate, 1e-3, window_ms, phase0)
    assert abs(n - rate * window_ms * 1e-3) <= 1.0


def test_counts_over_every_sub_window():
    # any window, not only from the start: sliding windows of a long train
    rate, dt = 73.0, 1e-3
    p, spikes = 0.0, []
    for _ in range(3000):
        p, f = encoder_step(p, rate * dt)
        spikes.append(f)
    c = np.concatenate([[0], np.cumsum(spikes)])
    for win in (10, 55, 400):
        counts = c[win:] - c[:-win]
        assert np.all(np.abs(counts - rate * win * dt) <= 1.0)


def test_saturates_at_one_pulse_per_substep():
    assert _count(5000.0, 1e-3, 100, 0.0) == 100
    p, f = encoder_step(0.7, 3.0)
    assert f == 1 and p == 1.0


def test_command_rates_gaussian_place_code():
    centers = np.linspace(0, np.pi, 6)
    out = np.empty(6)
    width = np.pi / 5
    for target in (0.0, 0.4, np.pi / 2, 3.0):
        command_rates(target, centers, width, 100.0, 2.0, out)
        expect = 2.0 + 100.0 * np.exp(-0.5 * ((target - centers) / width) ** 2)
        np.testing.assert_allclose(out, expect, rtol=1e-14)
        np.testing.assert_allclose(command_rates_np(target, centers, width, 100.0, 2.0), out, rtol=1e-14)
        assert np.argmax(out) == np.argmin(np.abs(centers - target))  # the place code
    command_rates(centers[2], centers, width, 100.0, 0.0, out)
    assert out[2] == 100.0


def test_encoder_increments_apply_noise_and_floor_at_zero():
    sens = np.array([10.0, 0.0, 200.0])
    cmd = np.array([50.0, 80.0])
    noise = np.array([0.5, 0.3, -2.0, 0.0, -0.25])
    inc = np.empty(5)
    encoder_increments(sens, cmd, 1e-3, noise, inc)
    np.testing.assert_allclose(inc, [0.015, 0.0, 0.0, 0.05, 0.06])


def test_noise_streams_keyed_and_deterministic():
    a = draw_encoder_noise(1, 2, 3, 0, 50, 19, 0.2)
    assert a.shape == (50, 19)
    assert np.array_equal(a, draw_encoder_noise(1, 2, 3, 0, 50, 19, 0.2))
    for other in [(2, 2, 3, 0), (1, 3, 3, 0), (1, 2, 4, 0), (1, 2, 3, 1)]:
        assert not np.array_equal(a, draw_encoder_noise(*other, 50, 19, 0.2))
    assert 0.15 < a.std() < 0.25
    assert not draw_encoder_noise(1, 2, 3, 0, 50, 19, 0.0).any()


def test_counts_property_any_rate_window_phase():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=200, deadline=None)
    @given(st.floats(0.0, 999.0), st.integers(1, 3000), st.floats(0.0, 0.999999))
    def prop(rate, n, phase0):
        assert abs(_count(rate, 1e-3, n, phase0) - rate * n * 1e-3) <= 1.0

    prop()
