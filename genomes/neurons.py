"""Leaky integrate-and-fire neurons with current-based exponential synapses.

Model (one neuron, all potentials relative to rest, in mV; currents written
as the voltage they produce across the membrane resistance, R*I [mV]):

    tau_m dV/dt   = -V + B + I_e + I_i          (B: bias, R*I_bias [mV])
    tau_e dI_e/dt = -I_e ;  I_e += w  on an arriving excitatory spike (w > 0)
    tau_i dI_i/dt = -I_i ;  I_i += w  on an arriving inhibitory spike (w < 0)
    V >= theta  ->  spike, V = V_reset, clamped for t_ref (absolute refractory)

The subthreshold system is linear, so one sub-step of length dt is integrated
exactly (Rotter & Diesmann 1999) with per-neuron factors computed once at
decode time (:func:`lif_propagators`):

    V'   = V d_m + B (1 - d_m) + I_e P_e + I_i P_i
    I_e' = I_e d_e,   I_i' = I_i d_i
    d_x  = exp(-dt / tau_x),
    P_s  = tau_s / (tau_s - tau_m) (d_s - d_m)       (-> dt/tau_m d_m as tau_s -> tau_m)

Under a constant drive B > theta (V_reset = 0, no synaptic input) the
inter-spike interval is T = t_ref + tau_m ln(B / (B - theta)); on the sub-step
grid a spike is detected at the first grid point at or past the crossing, so
the simulated interval is within one sub-step of T (tested).

See ``docs/controllers.md`` for the choices and their reasons.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from plant import libm

__all__ = ["lif_propagators", "lif_step", "analytic_isi"]


def lif_propagators(tau_m: np.ndarray, tau_syn: float, dt: float):
    """Exact one-step factors of the LIF membrane and one synapse type.

    Parameters
    ----------
    tau_m : array, any shape, membrane time constants [s], > 0.
    tau_syn : synaptic time constant [s], > 0.
    dt : sub-step [s], > 0.

    Returns
    -------
    (decay_m, prop_syn, decay_syn): ``decay_m = exp(-dt/tau_m)`` (shape of
    ``tau_m``), ``prop_syn`` the synaptic-current -> membrane propagator P_s
    [-] (shape of ``tau_m``), ``decay_syn = exp(-dt/tau_syn)`` (float).

    The form ``P_s = d_m (dt/tau_m) expm1(a)/a`` with
    ``a = dt (1/tau_m - 1/tau_syn)`` is the textbook formula rewritten so that
    it stays accurate when tau_m is close to tau_syn (a -> 0 gives the limit
    ``d_m dt / tau_m``).
    """
    tau_m = np.asarray(tau_m, dtype=np.float64)
    decay_m = libm.exp(-dt / tau_m)
    a = dt * (1.0 / tau_m - 1.0 / tau_syn)
    small = np.abs(a) < 1e-12
    safe_a = np.where(small, 1.0, a)
    ratio = np.where(small, 1.0 + 0.5 * a, libm.expm1(safe_a) / safe_a)
    prop = decay_m * (dt / tau_m) * ratio
    return decay_m, prop, math.exp(-dt / tau_syn)


def analytic_isi(drive_mv: float, theta_mv: float, tau_m_s: float, t_ref_s: float) -> float:
    """Inter-spike interval [s] of the LIF under constant drive R*I [mV] (V_reset = 0).

    ``T = t_ref + tau_m ln(RI / (RI - theta))``; ``inf`` when RI <= theta.
    """
    if drive_mv <= theta_mv:
        return float("inf")
    return t_ref_s + tau_m_s * math.log(drive_mv / (drive_mv - theta_mv))


@njit(cache=True, error_model="numpy")
def lif_step(v, ie, ii, refr, decay_m, bias_term, prop_e, prop_i, theta,
             decay_e, decay_i, v_reset, n_ref):
    """One exact sub-step of one LIF neuron (scalars in, scalars out).

    Inputs: membrane ``v`` [mV]; synaptic currents ``ie``, ``ii`` [mV] (R*I,
    including the current that arrives at this sub-step); refractory
    sub-steps left ``refr``; the neuron's factors ``decay_m``, ``bias_term``
    (= B (1 - decay_m)) [mV], ``prop_e``, ``prop_i``; threshold ``theta`` [mV];
    template ``decay_e``, ``decay_i``, ``v_reset`` [mV], ``n_ref`` [sub-steps].

    Returns ``(v, ie, ii, refr, fired)``: the state one sub-step later and 1 if
    the neuron fired at this sub-step (then ``v = v_reset``, ``refr = n_ref``).
    While refractory the membrane is held at ``v_reset``; the synaptic
    currents always decay.  Scalar arguments only: numba passes arrays with
    reference counting, which costs ~100 ns a call in an inner loop.
    """
    fired = 0
    if refr > 0:
        refr -= 1
        v = v_reset
    else:
        v = v * decay_m + bias_term + ie * prop_e + ii * prop_i
        if v >= theta:
            fired = 1
            v = v_reset
            refr = n_ref
    return v, ie * decay_e, ii * decay_i, refr, fired
