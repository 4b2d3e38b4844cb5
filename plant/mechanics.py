"""Joint torques, D and D', and the seed's exact linearised step (seed II, V).

Seed: ``shared/seed/000_13617814f67c44b2.txt``.  SI units: torques [N m]
(counterclockwise positive unless a name says otherwise), angles [rad],
D = thetaddot [rad/s^2], D' = dD/dtheta [1/s^2].
"""

import math

from plant.jit import law

from plant.muscle import unit_step

PI = math.pi


@law
def joint_spring_torque(theta, omega, K_s, B_s, chi):
    """Clockwise torque T_s of the torsional spring near pi (1), and dT_s/dtheta."""
    u = unit_step(theta - PI + chi)  # seed (2)
    Ts = (K_s * (theta - PI + chi) + B_s * omega) * u  # seed (1)
    return Ts, K_s * u  # seed (46): -K_s u(theta_0 - pi + chi)


@law
def zero_stop_torque(theta, omega, K_s, B_s, chi, enabled):
    """Counterclockwise torque of the mirror stop below chi (addition).

    The seed's geometry breaks below theta = 0 (seed-notes item 11); this stop
    mirrors (1) at the other end of the range.  Returns ``(T, dT/dtheta)``.
    """
    if enabled == 0.0:
        return 0.0, 0.0
    u = unit_step(chi - theta)
    return (K_s * (chi - theta) - B_s * omega) * u, -K_s * u


@law
def obstacle_torque(theta, omega, on, angle, direction, K_obs, B_obs, arm):
    """Compliant obstacle (addition, for the cutaneous sensors).

    The obstacle occupies ``direction * (theta - angle) > 0``.  Returns the
    counterclockwise torque on the limb, its theta-derivative and the contact
    force [N] at ``arm`` metres from the pivot.  No adhesion: force >= 0.
    """
    if on == 0.0:
        return 0.0, 0.0, 0.0
    pen = direction * (theta - angle)
    if pen <= 0.0:
        return 0.0, 0.0, 0.0
    push = K_obs * pen + B_obs * direction * omega
    if push <= 0.0:
        return 0.0, 0.0, 0.0
    return -direction * push, -K_obs, push / arm


@law
def weight_torque(sin_theta, cos_theta, m, g, L_com):
    """Weight torque (4c) [N m], counterclockwise toward pi (seed-notes item 6), and d/dtheta.

    Takes sin(theta) and cos(theta), which the step already has from ``geometry``.
    """
    return L_com * m * g * sin_theta, L_com * m * g * cos_theta  # seed (4c), (46)


@law
def linear_step(omega0, D, Dp, dt):
    """Exact solution of (44b) over one step from ``S = (0, omega0)``.

    The step re-linearises about theta_0 = theta(t - dt), so s1 = 0 at the start
    of the interval.  Returns ``(s1, s2) = (dtheta, omega)``.  The (45a)/(45b)
    terms ``(cosh - 1)/sigma^2`` and ``(1 - cos)/sigma^2`` are written as
    ``2 sinh^2(x/2)/sigma^2`` and ``2 sin^2(x/2)/sigma^2`` (the same numbers,
    without cancellation for small x = sigma dt).  The hyperbolic case takes
    sinh x, cosh x and 2 sinh^2(x/2) from one ``expm1(x)``, the oscillatory
    case sin x, cos x and 2 sin^2(x/2) from sin and cos of x/2 (identities,
    docs/model.md "Interpretations").
    """
    if Dp > 0.0:
        sigma = math.sqrt(Dp)  # seed (44c)
        r_sigma = 1.0 / sigma  # the step is one long dependency chain: few divisions
        em = math.expm1(sigma * dt)  # e^x - 1, x = sigma dt: one call gives all three
        r_2e = 0.5 / (em + 1.0)
        sh = em * (em + 2.0) * r_2e  # sinh x
        cm = em * em * r_2e  # cosh x - 1 = 2 sinh^2(x/2)
        s1 = sh * r_sigma * omega0 + cm * (r_sigma * r_sigma) * D  # seed (45a)
        s2 = (1.0 + cm) * omega0 + sh * r_sigma * D  # seed (45a)
    elif Dp < 0.0:
        sigma = math.sqrt(-Dp)  # seed (44c)
        hx = 0.5 * sigma * dt
        sh = math.sin(hx)
        ch = math.cos(hx)
        r_sigma = 1.0 / sigma
        sn = 2.0 * sh * ch  # sin x
        cm = 2.0 * sh * sh  # 1 - cos x = 2 sin^2(x/2)
        s1 = sn * r_sigma * omega0 + cm * (r_sigma * r_sigma) * D  # seed (45b)
        s2 = (1.0 - cm) * omega0 + sn * r_sigma * D  # seed (45b)
    else:
        s1 = dt * omega0 + 0.5 * dt * dt * D  # seed (45c)
        s2 = omega0 + dt * D  # seed (45c)
    return s1, s2
