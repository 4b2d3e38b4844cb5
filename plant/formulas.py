"""The seed's constants and formulas of the plant's derived quantities, as small pure functions.

Seed: R. Wells (2003), ``/work/shared/seed/000_13617814f67c44b2.txt``; equation
numbers are the seed's.  :class:`plant.params.PlantParams` builds its derived values
(fibre counts, k_min, C0, v_max, the SEC and PEC constants, the limb's inertia) from
these; ``plant.params`` re-exports them.
"""

from __future__ import annotations

import math

# ---- constants of the seed ----------------------------------------------------
TYPE_S, TYPE_FR, TYPE_FF = 0, 1, 2
FIBRE_TYPES = ("S", "FR", "FF")
#: average fibre diameters [um], seed text after (23b)
FIBRE_DIAMETER_UM = (17.0, 50.0, 94.0)
#: (26) coefficients [um^2 per S-fibre count]: per-fibre areas pi d^2/4 of (23b)
#: (227, 1963, 6940) times the fibre-count ratios of (25) (1, 0.46, 0.26).
EQ26_COEFF_UM2 = (227.0, 903.0, 1804.0)
#: fibres per FR / FF unit relative to an S unit, (25b), (25a)
EQ25_RATIO = (1.0, 0.46, 0.26)
#: maximum contractile stress T_Cmax per area [gf/cm^2], sec. III.A and (22)
#: ("about 2 kg/cm^2"); with a = 4 gf it gives (23a)'s 2e-3/k cm^2.
SIGMA_MAX_GF_PER_CM2 = 2000.0
#: newtons per gram-force (seed (12) text: "multiply by 9.807e-3")
GF_TO_N = 9.807e-3
#: (29) needs k > 0.1 (seed-notes item 8)
KMIN_FLOOR = 0.1
_UM2_PER_CM2 = 1.0e8


# ---- the seed's formulas as small pure functions ---------------------------------

def round_half_up(x: float) -> int:
    """Round to the nearest integer, halves up (not Python's banker's rounding)."""
    return int(math.floor(x + 0.5))


def _type_index(fibre_type: int | str) -> int:
    if isinstance(fibre_type, str):
        return FIBRE_TYPES.index(fibre_type)
    return int(fibre_type)


def a_eff_cm2(k: float, a_gf: float = 4.0) -> float:
    """Effective fibre area [cm^2] of a unit or muscle with force constant k, (23a).

    A_eff = a / (2000 gf/cm^2 * k) = 2e-3 / k cm^2 for a = 4 gf.
    """
    return a_gf / (SIGMA_MAX_GF_PER_CM2 * k)  # seed (23a)


def fibres_per_unit(mix: tuple[int, int, int], k_w: float,
                    a_gf: float = 4.0) -> tuple[int, int, int]:
    """Fibres per motor unit (n_S, n_FR, n_FF) for a muscle's unit mix, (26), (25).

    mix: (G_S, G_FR, G_FF) numbers of S, FR, FF units in the muscle.
    k_w: whole-muscle k_min [-].  a_gf: Hill a [gf] (the seed's 2e5 is 5e4 * a).

    n_S = ceil(A_eff / (227 G_S + 903 G_FR + 1804 G_FF)) with A_eff of (23a) in
    um^2 (the seed "rounds up", giving 169 for 5 S + 2 FR + 1 FF at k_w = 0.25);
    n_FR = round(0.46 n_S), n_FF = round(0.26 n_S), rounded half up (the seed's
    "rounding to an integer": 77.74 -> 78, 43.94 -> 44; floor would give 77, 43;
    ceil also gives 78, 44 here but not in general).  Returns 0 for a type whose
    fibre count rounds to 0 (the caller refuses it).
    """
    g = tuple(int(x) for x in mix)
    denom = sum(c * n for c, n in zip(EQ26_COEFF_UM2, g))
    if denom <= 0:
        raise ValueError("fibres_per_unit: the mix has no motor units")
    a_eff_um2 = a_eff_cm2(k_w, a_gf) * _UM2_PER_CM2          # seed (23a): 2e5/k_w um^2
    n_s = math.ceil(a_eff_um2 / denom)                      # seed (26), rounded up
    n_fr = round_half_up(EQ25_RATIO[TYPE_FR] * n_s)         # seed (25b)
    n_ff = round_half_up(EQ25_RATIO[TYPE_FF] * n_s)         # seed (25a)
    return (n_s, n_fr, n_ff)


def k_min_for(n_fibres: int, fibre_type: int | str, a_gf: float = 4.0) -> float:
    """k_min [-] of a unit of ``n_fibres`` fibres of one type, (24a).

    k_min = a / (2000 gf/cm^2 * n pi d^2 / 4) = 8e5 / (pi n d^2) for a = 4 gf,
    d in um.  fibre_type: "S"/"FR"/"FF" or 0/1/2.
    """
    d = FIBRE_DIAMETER_UM[_type_index(fibre_type)]
    area_cm2 = n_fibres * math.pi * d * d / 4.0 / _UM2_PER_CM2   # A_MU, text before (24a)
    return a_gf / (SIGMA_MAX_GF_PER_CM2 * area_cm2)                # seed (24a)


def c0_for(k_min: float, a_gf: float = 4.0) -> float:
    """Nominal force constant C0 = T_Cmax = a / k_min [gf], (24b)."""
    return a_gf / k_min  # seed (24b)


def v_max_for(k_min: float, b: float) -> float:
    """Maximum shortening speed v_max = b / k_min, (21)-(22); same unit as b."""
    return b / k_min  # seed (21), (22)


def k_sec0(k_min: float, c0_gf: float, b_cm_per_s: float, tau_B_s: float) -> float:
    """SEC stiffness constant K_SEC0 [gf/cm], (34).

    K_SEC0 = (1 + 16 k_min) / (b tau_B) * C0 / 16, b [cm/s], tau_B [s], C0 [gf].
    """
    return (1.0 + 16.0 * k_min) / (b_cm_per_s * tau_B_s) * c0_gf / 16.0  # seed (34)


def k_pec0(alpha: float, beta_gf_per_cm2: float, k_w: float, l0_cm: float,
           a_gf: float = 4.0) -> float:
    """PEC stiffness constant K_PEC0 = alpha beta A_eff / l0 [gf/cm], (15c), (23a)."""
    return alpha * beta_gf_per_cm2 * a_eff_cm2(k_w, a_gf) / l0_cm  # seed (15c)


def l_com(L1: float, L3: float, L4: float) -> float:
    """Pivot -> centre of mass [m] (seed text before (4c)): (L1 + L4 - L3)/2."""
    return (L1 + L4 - L3) / 2.0


def moment_of_inertia(mass: float, L1: float, L3: float, L4: float, r: float) -> float:
    """Moment of inertia of the limb about the pivot [kg m^2] (seed-notes item 7).

    A homogeneous cylinder of radius r [m] spanning -L3 .. L1 + L4 [m]:
    I_j = m [(L3^2 - L3 (L1+L4) + (L1+L4)^2)/3 + r^2/4]  (the seed's (6) swaps
    the segments; this is I_com + m L_com^2 by the parallel-axis theorem).
    """
    s = L1 + L4
    return mass * ((L3 * L3 - L3 * s + s * s) / 3.0 + r * r / 4.0)  # seed-notes item 7


# ---- the parameter set ----------------------------------------------------------------
