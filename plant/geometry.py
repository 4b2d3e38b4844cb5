"""Joint geometry of the seed's single-joint limb (seed sec. II and V.C).

Seed: "Kinetics and Muscle Modeling of a Single Degree of Freedom Joint, Part I:
Mechanics" (R. Wells, 2003), ``shared/seed/000_13617814f67c44b2.txt``.

All functions are scalar ``@njit`` laws on SI lengths [m] and angles [rad].
``theta`` is the joint angle, counterclockwise positive, ``theta = pi`` the limb
hanging straight down; the model is defined on ``0 <= theta <= pi``.  At the
range ends (3c)/(3d) and (47c)/(47d) are 0/0: the seed's limits are used there
(seed-notes item 11).
"""

import math

from plant.jit import law

PI = math.pi


@law
def interior_angles(theta, rho1, rho3):
    """Interior angles phi (at muscle 1's insertion) and psi (at muscle 2's).

    Returns ``(phi, psi)`` [rad].
    """
    h1 = 0.5 * (PI - theta)
    phi = h1 + math.atan(rho1 * math.tan(h1))  # seed (3a)
    h3 = 0.5 * theta
    psi = h3 + math.atan(rho3 * math.tan(h3))  # seed (3b)
    return phi, psi


@law
def muscle_lengths(theta, L1, L2, L3, sphi, spsi):
    """Muscle lengths ``(l1, l2)`` [m] at joint angle ``theta``.

    Uses the seed's law-of-sines forms with their limits at 0 and pi;
    ``sphi``, ``spsi`` are sin(phi), sin(psi).
    """
    if theta >= PI:
        l1 = L1 + L2  # seed: lim_{theta->pi} l1
        l2 = L2 - L3  # seed: lim_{theta->pi} l2
    elif theta <= 0.0:
        l1 = L2 - L1  # seed: lim_{theta->0} l1
        l2 = L2 + L3  # seed: lim_{theta->0} l2
    else:
        # sin(theta) = sin(pi - theta): each numerator is written in the half-angle
        # its denominator uses, so l -> its limit exactly at both ends (no ulp of
        # pi leaking into a 0/0; docs/model.md "Interpretations")
        l1 = L2 * math.sin(PI - theta) / sphi  # seed (3c)
        l2 = L2 * math.sin(theta) / spsi  # seed (3d)
    return l1, l2


@law
def angle_derivatives(theta, rho1, rho3):
    """``(dphi/dtheta, dpsi/dtheta)`` [-] from (47a)/(47b).

    (52)'s time-derivative forms are wrong (seed-notes item 5); these are used
    for dphi/dt = (dphi/dtheta) thetadot as well.
    """
    dphi = -0.5 * (1.0 + 2.0 * rho1 / (1.0 + rho1 * rho1 + (1.0 - rho1 * rho1) * math.cos(PI - theta)))  # seed (47a)
    dpsi = 0.5 * (1.0 + 2.0 * rho3 / (1.0 + rho3 * rho3 + (1.0 - rho3 * rho3) * math.cos(theta)))  # seed (47b)
    return dphi, dpsi


@law
def length_derivatives(theta, L1, L2, L3, l1, l2):
    """``(dl1/dtheta, dl2/dtheta)`` [m/rad]; zero at the range ends (seed V.C).

    (47c)/(47d) are differences of two terms that each grow like 1/phi (or
    1/psi) near the range ends: written literally they lose all accuracy
    within 1e-5 rad of 0 or pi (docs/model.md "Interpretations").  The same
    derivatives, with (3c) = (3d) = the law of cosines substituted, are
    ``dl1/dtheta = L1 L2 sin(theta)/l1`` and ``dl2/dtheta = -L2 L3 sin(theta)/l2``,
    which have no cancellation anywhere (tested equal to (47c)/(47d)).
    """
    if theta >= PI or theta <= 0.0:
        return 0.0, 0.0  # seed: "at these positions ... the derivatives are zero"
    st = math.sin(theta)
    dl1 = L1 * L2 * st / l1  # seed (47c), equivalent form
    dl2 = -L2 * L3 * st / l2  # seed (47d), equivalent form
    return dl1, dl2


@law
def length_derivatives_literal(theta, L2, sphi, cphi, spsi, cpsi, dphi, dpsi):
    """(47c)/(47d) exactly as printed; kept for the test that they agree."""
    if theta >= PI or theta <= 0.0:
        return 0.0, 0.0
    dl1 = L2 * (math.cos(theta) / sphi - math.sin(theta) * cphi / (sphi * sphi) * dphi)  # seed (47c)
    dl2 = -L2 * (math.cos(PI - theta) / spsi + math.sin(PI - theta) * cpsi / (spsi * spsi) * dpsi)  # seed (47d)
    return dl1, dl2


@law
def geometry(theta, L1, L2, L3, rho1, rho3):
    """Everything the step needs from the geometry at ``theta``.

    Returns ``(sin phi, cos phi, sin psi, cos psi, l1, l2, dl1/dtheta,
    dl2/dtheta, dphi/dtheta, dpsi/dtheta, sin theta, cos theta)``, lengths
    in m.

    (3a)-(3d) are evaluated in their equivalent triangle form (docs/model.md
    "Interpretations"): one sine and one cosine of theta instead of two tangents, two
    arctangents and eight sines and cosines.  (3c)/(3d) are the law of sines
    of the triangles (pivot, origin of the muscle, insertion), so with
    ``c = cos theta``

    - ``l1^2 = L1^2 + L2^2 - 2 L1 L2 c``, ``l2^2 = L2^2 + L3^2 + 2 L2 L3 c``;
    - ``sin phi = L2 sin(theta) / l1`` ((3c) solved for sin phi),
      ``cos phi = (L1 - L2 c) / l1``;
    - ``sin psi = L2 sin(theta) / l2`` ((3d)), ``cos psi = (L3 + L2 c) / l2``.

    These are the same numbers as (3a)/(3b) (``interior_angles``) to rounding
    (tested), with no 0/0 at the range ends; the ends return the seed's limits
    exactly.
    """
    if theta >= PI:
        st = 0.0
        ct = -1.0
        sphi, cphi, spsi, cpsi = 0.0, 1.0, 0.0, -1.0  # seed: phi -> 0, psi -> pi
        l1 = L1 + L2  # seed: lim_{theta->pi} l1
        l2 = L2 - L3  # seed: lim_{theta->pi} l2
        dl1 = 0.0  # seed: "at these positions ... the derivatives are zero"
        dl2 = 0.0
    elif theta <= 0.0:
        st = 0.0
        ct = 1.0
        sphi, cphi, spsi, cpsi = 0.0, -1.0, 0.0, 1.0  # seed: phi -> pi, psi -> 0
        l1 = L2 - L1  # seed: lim_{theta->0} l1
        l2 = L2 + L3  # seed: lim_{theta->0} l2
        dl1 = 0.0
        dl2 = 0.0
    else:
        st = math.sin(theta)
        ct = math.cos(theta)
        l1 = math.sqrt(L1 * L1 + L2 * L2 - 2.0 * L1 * L2 * ct)  # seed (3c), law-of-cosines form
        l2 = math.sqrt(L2 * L2 + L3 * L3 + 2.0 * L2 * L3 * ct)  # seed (3d), law-of-cosines form
        r1 = 1.0 / l1
        r2 = 1.0 / l2
        sphi = L2 * st * r1  # seed (3a) via (3c): sin phi = L2 sin(pi - theta) / l1
        cphi = (L1 - L2 * ct) * r1  # seed (3a): cos phi of the same triangle
        spsi = L2 * st * r2  # seed (3b) via (3d): sin psi = L2 sin(theta) / l2
        cpsi = (L3 + L2 * ct) * r2  # seed (3b): cos psi of the same triangle
        dl1 = L1 * L2 * st * r1  # seed (47c), equivalent form (length_derivatives)
        dl2 = -L2 * L3 * st * r2  # seed (47d), equivalent form
    dphi = -0.5 * (1.0 + 2.0 * rho1 / (1.0 + rho1 * rho1 - (1.0 - rho1 * rho1) * ct))  # seed (47a), cos(pi - theta) = -c
    dpsi = 0.5 * (1.0 + 2.0 * rho3 / (1.0 + rho3 * rho3 + (1.0 - rho3 * rho3) * ct))  # seed (47b)
    return sphi, cphi, spsi, cpsi, l1, l2, dl1, dl2, dphi, dpsi, st, ct


@law
def geometry_literal(theta, L1, L2, L3, rho1, rho3):
    """The geometry exactly as the seed prints (3a)-(3d), (47a)-(47d).

    Same return tuple as :func:`geometry` (which the kernels use); kept so
    the tests can check that the two agree.
    """
    phi, psi = interior_angles(theta, rho1, rho3)
    sphi = math.sin(phi)
    cphi = math.cos(phi)
    spsi = math.sin(psi)
    cpsi = math.cos(psi)
    l1, l2 = muscle_lengths(theta, L1, L2, L3, sphi, spsi)
    dphi, dpsi = angle_derivatives(theta, rho1, rho3)
    dl1, dl2 = length_derivatives(theta, L1, L2, L3, l1, l2)
    return sphi, cphi, spsi, cpsi, l1, l2, dl1, dl2, dphi, dpsi, math.sin(theta), math.cos(theta)
