"""The plant's parameter set: one frozen, validated :class:`PlantParams`.

Seed: R. Wells, "Kinetics and Muscle Modeling of a Single Degree of Freedom
Joint, Part I: Mechanics" (2003), ``/work/shared/seed/000_13617814f67c44b2.txt``;
equation numbers below are the seed's.  ``seed-notes item N`` refers to
``/work/shared/docs/seed-notes.md``.  Every default is a field of
:class:`PlantParams` below (the one place they live), with its unit and reason
in the field's metadata; ``docs/parameters.md`` tabulates them and the derived
values.

Units: the field name carries the unit (``_m``, ``_kg``, ``_s``, ``_ms``,
``_cm``, ``_gf``, ``_rad``...).  Joint quantities are SI; muscle quantities are
in the seed's gram-force / cm / s (seed-notes item 12).  The kernel arrays
(:meth:`PlantParams.kernel_arrays`) follow ``plant/layout.py`` exactly,
including its units (time constants there are in seconds).

Motor units: ``pool = "seed"`` (the default) builds each muscle from its seed
mix (``mix_*``, (25)-(26)); ``pool = "graded"`` from ``pool_units`` units on an
exponential size ladder (``plant/pool.py``, Fuglevand, Winter & Patla 1993),
their sum of nominal C0 the seed mix's times ``pool_force_scale``.  Per-type
desensitization scales (``desens_scale_*``) and metabolic heat rates
(``metabolic_rate_*``) apply to either pool.  These departures from the seed are
in ``docs/model.md`` ("Graded pools, type-specific desensitization and
metabolic weights").

The module imports nothing from ``neuroevo``: refusals raise
:class:`PlantParamsError` (a ``ValueError``) with a one-line message naming the
key, e.g. ``plant parameter 'mass_kg': must be > 0, got -1.0``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from plant import pool
from plant.formulas import (  # the seed's constants and formulas, re-exported
    FIBRE_DIAMETER_UM, FIBRE_TYPES, GF_TO_N, KMIN_FLOOR,
    SIGMA_MAX_GF_PER_CM2, TYPE_FF, TYPE_FR, TYPE_S, a_eff_cm2,
    c0_for, fibres_per_unit, k_min_for, k_pec0, k_sec0, l_com, moment_of_inertia,
    round_half_up, v_max_for,
)
# the kernel arrays (plant/kernel_arrays.py) and the fields' declarations and checks
# (plant/param_fields.py) live in their own modules; short local names for the field
# declarations below
from plant.kernel_arrays import PlantArrays, build_kernel_arrays
from plant.param_fields import (NON_NEGATIVE as _NONNEG, POSITIVE as _POS, PlantParamsError,
                                coerce_field as _coerce, param_field as _p, refuse as _fail)

__all__ = [
    "PlantParams", "PlantParamsError", "PlantArrays",
    "FIBRE_TYPES", "FIBRE_DIAMETER_UM", "TYPE_S", "TYPE_FR", "TYPE_FF",
    "GF_TO_N", "SIGMA_MAX_GF_PER_CM2", "KMIN_FLOOR",
    "fibres_per_unit", "k_min_for", "c0_for", "v_max_for", "k_sec0", "k_pec0",
    "a_eff_cm2", "moment_of_inertia", "l_com", "round_half_up",
]


@dataclass(frozen=True)
class PlantParams:
    """One frozen, validated parameter set of the plant (seed sec. II-IV).

    Construct with keyword arguments or :meth:`from_dict`; every field has a
    documented default, so ``PlantParams()`` is the reference plant.  Invalid
    values raise :class:`PlantParamsError` naming the key.  Derived quantities
    (fibres per unit, k_min, C0, K_SEC0, K_PEC0, I_j, ...) are computed from the
    seed's formulas on first use and cached; :meth:`kernel_arrays` gives the
    arrays of ``plant/layout.py``.
    """

    # --- integration ---
    dt_s: float = _p(0.010, "s", "plant step; seed sec. IV.A: 'a dt of 10 msec should be "
                     "adequate' (and the desensitization block (39) runs at 10 ms)",
                     check=("interval_oc", 0.0, 0.1))
    g_m_per_s2: float = _p(9.807, "m/s^2", "gravity, seed fig. 1 caption", check=_NONNEG)
    # --- geometry and mass (seed-notes item 10: not given by the seed) ---
    L1_m: float = _p(0.025, "m", "our choice: pivot -> muscle-1 insertion; muscle 1 spans "
                     "[L2-L1, L2+L1] = [0.175, 0.225] m, so the seed's 20 cm worked l0 is mid-range",
                     check=_POS)
    L2_m: float = _p(0.20, "m", "our choice: pivot -> muscle origins; = the seed's worked "
                     "l0 = 20 cm so both muscles rest at mid-range", check=_POS)
    L3_m: float = _p(0.025, "m", "our choice: pivot -> muscle-2 insertion behind the pivot; "
                     "= L1 for a symmetric pair, range [0.175, 0.225] m", check=_POS)
    L4_m: float = _p(0.275, "m", "our choice: muscle-1 insertion -> limb tip; limb length "
                     "L1+L3+L4 = 0.325 m, a small-animal forelimb", check=_POS)
    radius_m: float = _p(0.01, "m", "our choice: limb (cylinder) radius, fig. 1", check=_POS)
    mass_kg: float = _p(0.03, "kg", "our choice: 30 g limb, so that the seed's 16 gf muscles "
                        "times f = 40 give several times the peak weight torque", check=_POS)
    # --- joint spring (1) and the range ends ---
    K_s_Nm_per_rad: float = _p(4.0, "N m/rad", "our choice: K_s chi = 0.14 N m, 3.5x the peak "
                               "weight torque and ~20x muscle 2's torque at pi - chi; natural "
                               "period 2 pi sqrt(I_j/K_s) = 91 ms (9 steps)", check=_NONNEG)
    B_s_Nms_per_rad: float = _p(0.012, "N m s/rad", "our choice: B_s dt / I_j = 0.14 <= 0.2 "
                                "(seed-notes item 19: the damping is explicit over a step)",
                                check=_NONNEG)
    chi_rad: float = _p(0.035, "rad", "seed sec. II: 'for example, 2 degrees or 0.035 radians'",
                        check=("interval_oo", 0.0, math.pi / 4))
    stop_at_zero: bool = _p(True, "-", "addition (seed-notes item 11): a mirror of the (1) "
                            "spring (same K_s, B_s) for theta < chi, so theta stays in (0, pi)",
                            kind="bool")
    # --- muscles ---
    force_multiplier: float = _p(40.0, "-", "f of (41); our choice: peak muscle torque "
                                 "L1 f 16 gf = 0.157 N m is 3.9x the peak weight torque "
                                 "m g L_com = 0.040 N m (seed-notes item 19: several times, "
                                 "not hundreds)", check=_POS)
    k_w: float = _p(0.25, "-", "whole-muscle k_min, seed's example for (26) (seed range "
                    "0.15 < k_w < 0.25)", check=("interval_oo", 0.0, 1.0))
    mix_1_S: int = _p(5, "units", "seed's example mix for (26): 5 S + 2 FR + 1 FF",
                      kind="int", check=_NONNEG)
    mix_1_FR: int = _p(2, "units", "seed's example mix", kind="int", check=_NONNEG)
    mix_1_FF: int = _p(1, "units", "seed's example mix", kind="int", check=_NONNEG)
    mix_2_S: int = _p(5, "units", "seed's example mix (muscle 2 mirrors muscle 1)",
                      kind="int", check=_NONNEG)
    mix_2_FR: int = _p(2, "units", "seed's example mix", kind="int", check=_NONNEG)
    mix_2_FF: int = _p(1, "units", "seed's example mix", kind="int", check=_NONNEG)
    l0_1_cm: float = _p(20.0, "cm", "seed's worked example (l0 = 20 cm), mid-range of muscle 1",
                        check=_POS)
    l0_2_cm: float = _p(20.0, "cm", "seed's worked example (l0 = 20 cm), mid-range of muscle 2",
                        check=_POS)
    hill_a_gf: float = _p(4.0, "gf", "Hill a, seed (20) text ('toad value' a = 4 grams)",
                          check=_POS)
    hill_b_per_l0: float = _p(0.2, "l0/s", "Hill b = 0.2 l0 per s (l0 in cm gives cm/s), "
                              "seed (20) text", check=_POS)
    alpha_pec: float = _p(12.0, "-", "PEC exponent alpha of (12), seed ballpark", check=_POS)
    beta_pec_gf_per_cm2: float = _p(8.3, "gf/cm^2", "beta of (12), seed ballpark", check=_POS)
    alpha_sec_per_cm: float = _p(1.0, "1/cm", "our choice (seed gives none, (18a)): a unit's "
                                 "SEC stretch at full tension is C0/K_SEC0 = 0.1-0.4 cm, so "
                                 "alpha_s = 1/cm makes the tendon mildly nonlinear there, the "
                                 "same order as the PEC's alpha/l0 = 0.6/cm", check=_POS)
    tau_B_S_ms: float = _p(150.0, "ms", "S-unit Hill time constant for (34), seed text "
                           "before (34)", check=_POS)
    tau_B_FR_ms: float = _p(85.0, "ms", "FR-unit Hill time constant for (34), seed text",
                            check=_POS)
    tau_B_FF_ms: float = _p(64.0, "ms", "FF-unit Hill time constant for (34), seed text",
                            check=_POS)
    tau_S_ms: float = _p(35.0, "ms", "contraction time constant of (11)/(38) for S units; "
                         "seed sec. III.A: 3 to 3.5x the fast 10 ms (seed-notes item 9): "
                         "we take 3.5x", check=_POS)
    tau_FR_ms: float = _p(10.0, "ms", "contraction time constant for FR units: sec. III.A "
                          "(~10 ms for fast fibres) and sec. IV.C (end plate 10 ms) agree",
                          check=_POS)
    tau_FF_ms: float = _p(10.0, "ms", "contraction time constant for FF units (as FR)",
                          check=_POS)
    desens_volley_aps: int = _p(20, "APs", "volley length n that desensitizes; eps = 2^(1-n) "
                                "of (39) as resolved in seed-notes item 1 (seed: 10 to 20 APs; "
                                "its eps for 20 APs is 2e-6 = 2^-19)", kind="int",
                                check=("interval_cc", 1, 50))
    # --- graded motor-unit pools (issue 20; departures from the seed: docs/model.md,
    # "Graded pools"; plant/pool.py) ---
    pool: Literal["seed", "graded"] = _p(
        "seed", "-", "seed: the seed's example mix (mix_*); graded: pool_units units a muscle "
        "on an exponential size ladder (Fuglevand, Winter & Patla 1993)", kind="choice",
        check=("choice", ("seed", "graded")))
    pool_units: int = _p(40, "units", "units per muscle of a graded pool (Fuglevand et al. 1993 "
                         "use 120; 40 keeps a generation cheap); >= 3 so that size order "
                         "is defined beyond a pair", kind="int", check=("interval_cc", 3, 500))
    pool_force_range: float = _p(100.0, "-", "largest / smallest nominal C0 of a graded pool "
                                 "(Fuglevand et al. 1993: twitch forces over a 100-fold range)",
                                 check=("gt", 1.0))
    pool_time_range: float = _p(3.0, "-", "fold range of contraction and Hill time constants "
                                "the size law gives over pool_force_range (Fuglevand et al. 1993: "
                                "contraction times inverse to size over a 3-fold range); applied "
                                "within each type around the seed's type value; 1: no size law",
                                check=("ge", 1.0))
    pool_fraction_S: float = _p(0.625, "-", "share of S units (the smallest) in a graded pool; "
                                "the seed's example mix 5/8", check=("interval_cc", 0.0, 1.0))
    pool_fraction_FR: float = _p(0.25, "-", "share of FR units; the seed's 2/8",
                                 check=("interval_cc", 0.0, 1.0))
    pool_fraction_FF: float = _p(0.125, "-", "share of FF units (the largest); the seed's 1/8",
                                 check=("interval_cc", 0.0, 1.0))
    pool_force_scale: float = _p(1.0, "-", "a graded muscle's sum of nominal C0 over the seed "
                                 "mix's (mix_*); 1 keeps the limb's mechanics, > 1 lets the "
                                 "muscle's maximal force grow", check=_POS)
    # --- type-specific desensitization and energy (issue 20; docs/model.md) ---
    desens_scale_S: float = _p(1.0, "-", "S units desensitize after desens_scale_S * "
                               "desens_volley_aps consecutive APs (eps of (39) per type); "
                               "1: the seed (one rule for every type)", check=_POS)
    desens_scale_FR: float = _p(1.0, "-", "as desens_scale_S, for FR units", check=_POS)
    desens_scale_FF: float = _p(1.0, "-", "as desens_scale_S, for FF units", check=_POS)
    metabolic_rate_S_W_per_kg: float = _p(
        25.0, "W/kg", "activation-maintenance heat rate of slow fibres at full activation "
        "(Umberger, Gerritsen & Martin 2003: 1.28 %FT + 25 W/kg at 0 % fast); weights an S "
        "pulse in effort_mode metabolic", check=_POS)
    metabolic_rate_FR_W_per_kg: float = _p(
        89.0, "W/kg", "our choice between S and FF: Umberger et al.'s rate at 50 % fast "
        "fibres (their model has two fibre types, not three)", check=_POS)
    metabolic_rate_FF_W_per_kg: float = _p(
        153.0, "W/kg", "fast fibres, Umberger et al. 2003 at 100 % fast: 1.28 * 100 + 25",
        check=_POS)
    # --- numerical scheme ---
    dprime: Literal["analytic", "finite_difference"] = _p(
        "analytic", "-", "D' of (46): the seed's analytic derivative (chain rule of the "
        "scheme, seed-notes item 17) or a finite difference (issue 2)", kind="choice",
        check=("choice", ("analytic", "finite_difference")))
    fd_h_rad: float = _p(1e-6, "rad", "finite-difference step for D' (our choice)",
                         check=("interval_oc", 0.0, 0.01))
    # --- obstacle (issue 2) ---
    obstacle_enabled: bool = _p(False, "-", "an obstacle is an experiment option; off by default",
                                kind="bool")
    obstacle_angle_rad: float = _p(1.0, "rad", "our choice: contact angle, inside (chi, pi - chi)",
                                   check=("interval_oo", 0.0, math.pi))
    obstacle_dir: int = _p(1, "-", "+1: the obstacle occupies theta > angle; -1: theta < angle",
                           kind="int", check=("choice", (1, -1)))
    obstacle_stiffness_Nm_per_rad: float = _p(5.0, "N m/rad", "our choice: the peak muscle "
                                              "torque 0.157 N m indents it by 0.03 rad",
                                              check=_NONNEG)
    obstacle_damping_Nms_per_rad: float = _p(0.012, "N m s/rad", "our choice: as B_s "
                                             "(damping dt / I_j = 0.14)", check=_NONNEG)
    obstacle_arm_m: float | None = _p(None, "m", "pivot -> contact point; None means the limb "
                                      "tip, L1 + L4", kind="float_or_none", check=_POS)
    # --- afferent gains (Part II is not in the seed; our choices, see docs/parameters.md) ---
    gain_Ia_velocity_Hz_per_m_per_s: float = _p(
        800.0, "Hz/(m/s)", "dl/dt at 5 rad/s joint speed is ~ L1 L2 / l * 5 = 0.125 m/s -> 100 Hz",
        check=_NONNEG)
    gain_Ia_stretch_Hz_per_m: float = _p(
        2000.0, "Hz/m", "full stretch l - l0 = 0.025 m -> 50 Hz (an admixture on the velocity)",
        check=_NONNEG)
    gain_Ib_Hz_per_N: float = _p(
        30.0, "Hz/N", "muscle force up to f a/k_w = 6.3 N -> 188 Hz; 1 N -> 30 Hz", check=_NONNEG)
    gain_II_Hz_per_m: float = _p(
        8000.0, "Hz/m", "full stretch 0.025 m -> 200 Hz; 0.2 rad of joint motion "
        "(~5 mm) -> 40 Hz", check=_NONNEG)
    gain_III_Hz_per_m: float = _p(
        8000.0, "Hz/m", "bulge (l0 - x1)+ up to ~0.026 m at the shortest muscle -> ~200 Hz",
        check=_NONNEG)
    gain_joint_Hz_per_rad_per_s: float = _p(
        20.0, "Hz/(rad/s)", "5 rad/s -> 100 Hz, 10 rad/s saturates", check=_NONNEG)
    gain_noci_pi_Hz_per_Nm: float = _p(
        1400.0, "Hz/(N m)", "rate proportional to T_s of (1) (seed sec. II); K_s chi = 0.14 N m "
        "-> 196 Hz at the bottom of the zone", check=_NONNEG)
    gain_noci_0_Hz_per_rad: float = _p(
        5700.0, "Hz/rad", "rate proportional to (chi - theta)u(chi - theta) (seed sec. II); "
        "chi = 0.035 rad deep -> 200 Hz", check=_NONNEG)
    gain_cutaneous_Hz_per_N: float = _p(
        400.0, "Hz/N", "peak muscle torque against an obstacle at the tip gives 0.157/0.3 = "
        "0.52 N -> 200 Hz; a 0.1 N touch -> 40 Hz", check=_NONNEG)
    rate_max_hz: float = _p(200.0, "Hz", "afferent rates are clipped to this (our choice)",
                            check=_POS)

    # ---------------------------------------------------------------- validation
    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _coerce(f, getattr(self, f.name)))
        self._validate_relations()

    def _validate_relations(self) -> None:
        L1, L2, L3 = self.L1_m, self.L2_m, self.L3_m
        if not L1 < L2:
            _fail("L1_m", f"must be < L2_m = {L2!r} (geometry (3) needs L2 > L1)", L1)
        if not L3 < L2:
            _fail("L3_m", f"must be < L2_m = {L2!r} (geometry (3) needs L2 > L3)", L3)
        for m, (key, half) in enumerate((("l0_1_cm", L1), ("l0_2_cm", L3)), start=1):
            lo, hi = 100.0 * (L2 - half), 100.0 * (L2 + half)
            v = getattr(self, key)
            if not lo <= v <= hi:
                _fail(key, f"must lie in muscle {m}'s geometric length range "
                      f"[{lo:.6g}, {hi:.6g}] cm", v)
        for m in (1, 2):
            mix = self.mix(m)
            if sum(mix) == 0:
                raise PlantParamsError(
                    f"plant parameter 'mix_{m}_S': muscle {m} has no motor units "
                    f"(mix_{m}_S + mix_{m}_FR + mix_{m}_FF must be >= 1)")
            n = fibres_per_unit(mix, self.k_w, self.hill_a_gf)
            for t, name in enumerate(FIBRE_TYPES):
                if mix[t] == 0:
                    continue
                if n[t] < 1:
                    raise PlantParamsError(
                        f"plant parameter 'mix_{m}_{name}': muscle {m} has too many units "
                        f"({sum(mix)}) for k_w = {self.k_w!r}: its {name} units would get "
                        f"{n[t]} fibres (seed (25), (26)); use fewer units")
                km = k_min_for(n[t], t, self.hill_a_gf)
                if not km > KMIN_FLOOR:
                    raise PlantParamsError(
                        f"plant parameter 'k_w': gives k_min = {km:.4g} for muscle {m}'s "
                        f"{name} units (mix_{m}_* = {mix}), must be > {KMIN_FLOOR} "
                        f"(seed (29)); raise k_w or add units to muscle {m}")
        self._validate_pool()
        ij = self.I_j_kgm2
        for key in ("B_s_Nms_per_rad", "obstacle_damping_Nms_per_rad"):
            r = getattr(self, key) * self.dt_s / ij
            if r > 0.5:
                _fail(key, f"must keep damping * dt_s / I_j <= 0.5 (explicit damping over a "
                      f"step, seed-notes item 19; I_j = {ij:.4g} kg m^2, ratio {r:.3g})",
                      getattr(self, key))
        if self.obstacle_arm_m is not None and self.obstacle_arm_m > self.L1_m + self.L4_m:
            _fail("obstacle_arm_m", f"must be <= L1_m + L4_m = {self.L1_m + self.L4_m!r} "
                  "(a point on the limb)", self.obstacle_arm_m)

    def _validate_pool(self) -> None:
        """Type fractions, type desensitization scales and a graded pool's extremes."""
        fr = self.pool_fractions
        if abs(sum(fr) - 1.0) > 1e-9:
            raise PlantParamsError(
                "plant parameter 'pool_fraction_S': pool_fraction_S + pool_fraction_FR + "
                f"pool_fraction_FF must sum to 1, got {sum(fr)!r}")
        for t, name in enumerate(FIBRE_TYPES):
            key = f"desens_scale_{name}"
            n = self.desens_scales[t] * self.desens_volley_aps
            if not 1.0 <= n <= 50.0:
                _fail(key, f"{key} * desens_volley_aps ({self.desens_volley_aps}) must be in "
                      f"[1, 50] APs (a volley the first block (39) can count), got {n:g} from",
                      self.desens_scales[t])
        if self.pool != "graded":
            return
        for m in (1, 2):
            tab = self._graded_muscle(m)
            if tab["n_fibres"].min() < 1:
                raise PlantParamsError(
                    f"plant parameter 'pool_units': muscle {m}'s smallest unit would get "
                    f"{tab['c0_gf'][0]:.3g} gf, less than one fibre (seed (24a)): use fewer "
                    "units, a smaller pool_force_range or a larger pool_force_scale")
            if not tab["k_min"].min() > KMIN_FLOOR:
                raise PlantParamsError(
                    f"plant parameter 'pool_force_scale': muscle {m}'s largest unit would get "
                    f"k_min = {tab['k_min'].min():.4g}, must be > {KMIN_FLOOR} (seed (29)); "
                    "lower pool_force_scale or add units")

    @property
    def pool_fractions(self) -> tuple[float, float, float]:
        """(f_S, f_FR, f_FF) of a graded pool."""
        return (self.pool_fraction_S, self.pool_fraction_FR, self.pool_fraction_FF)

    @property
    def desens_scales(self) -> tuple[float, float, float]:
        """Desensitization volley scales (S, FR, FF), see ``desens_scale_S``."""
        return (self.desens_scale_S, self.desens_scale_FR, self.desens_scale_FF)

    @property
    def metabolic_rates_W_per_kg(self) -> tuple[float, float, float]:
        """Activation-maintenance heat rates (S, FR, FF) [W/kg] of ``effort_metabolic``."""
        return (self.metabolic_rate_S_W_per_kg, self.metabolic_rate_FR_W_per_kg,
                self.metabolic_rate_FF_W_per_kg)

    # ------------------------------------------------------------ dict round trip
    def to_dict(self) -> dict[str, Any]:
        """All fields as a flat, JSON-serialisable dict (exact round trip)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "PlantParams":
        """Build from a flat dict of field names; missing keys take their defaults.

        Unknown keys, wrong types and invalid values raise :class:`PlantParamsError`.
        """
        if not isinstance(d, dict):
            raise PlantParamsError(f"plant parameters: expected a mapping, got {type(d).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        for k in d:
            if k not in names:
                raise PlantParamsError(f"plant parameter {k!r}: unknown key")
        return cls(**d)

    @classmethod
    def field_docs(cls) -> list[tuple[str, Any, str, str]]:
        """(key, default, unit, reason) of every field, in declaration order."""
        return [(f.name, f.default, f.metadata["unit"], f.metadata["reason"])
                for f in dataclasses.fields(cls)]

    # ---------------------------------------------------------------- motor units
    def mix(self, muscle: int) -> tuple[int, int, int]:
        """(G_S, G_FR, G_FF) of muscle 1 or 2."""
        return tuple(getattr(self, f"mix_{muscle}_{t}") for t in FIBRE_TYPES)

    def fibres(self, muscle: int) -> tuple[int, int, int]:
        """Fibres per unit (n_S, n_FR, n_FF) of muscle 1 or 2's seed mix, (26), (25).

        A graded pool's units have their own counts (:attr:`mu_n_fibres`); the seed mix
        still sets their muscle's total force (:meth:`seed_muscle_c0_gf`).
        """
        return fibres_per_unit(self.mix(muscle), self.k_w, self.hill_a_gf)

    @functools.cached_property
    def n_mu(self) -> int:
        """Total number of motor units (both muscles)."""
        if self.pool == "graded":
            return 2 * self.pool_units
        return sum(self.mix(1)) + sum(self.mix(2))

    def seed_muscle_c0_gf(self, muscle: int) -> float:
        """Sum of nominal C0 [gf] of muscle 1 or 2 built from its seed mix (mix_*), (24b)."""
        mix, n = self.mix(muscle), self.fibres(muscle)
        return float(sum(g * c0_for(k_min_for(n[t], t, self.hill_a_gf), self.hill_a_gf)
                         for t, g in enumerate(mix)))

    def _graded_muscle(self, muscle: int) -> dict[str, np.ndarray]:
        """One muscle of a graded pool (plant/pool.py): ``(pool_units,)`` arrays in size order.

        Keys: size [-] (smallest 1), type, c0_gf, k_min (a / C0, (24b) solved for k_min),
        n_fibres (C0 / (2000 gf/cm^2 pi d^2 / 4), (24a)-(24b), rounded half up; reported
        only), tau_s, tau_B_s [s].
        """
        n, R = self.pool_units, self.pool_force_range
        size = pool.size_ladder(n, R)
        typ = pool.unit_types_by_size(n, self.pool_fractions)
        c0 = pool.scaled_c0(size, self.pool_force_scale * self.seed_muscle_c0_gf(muscle))
        gamma = pool.time_exponent(self.pool_time_range, R)
        tau = pool.times_by_size(size, typ, (self.tau_S_ms * 1e-3, self.tau_FR_ms * 1e-3,
                                             self.tau_FF_ms * 1e-3), gamma)
        tau_b = pool.times_by_size(size, typ, (self.tau_B_S_ms * 1e-3, self.tau_B_FR_ms * 1e-3,
                                               self.tau_B_FF_ms * 1e-3), gamma)
        d = np.array(FIBRE_DIAMETER_UM)[typ]
        fibre_area_cm2 = math.pi * d * d / 4.0 * 1e-8
        nfib = np.array([round_half_up(x) for x in c0 / SIGMA_MAX_GF_PER_CM2 / fibre_area_cm2],
                        dtype=np.int64)
        return {"size": size, "type": typ, "c0_gf": c0, "k_min": self.hill_a_gf / c0,
                "n_fibres": nfib, "tau_s": tau, "tau_B_s": tau_b}

    @functools.cached_property
    def _unit_table(self) -> dict[str, np.ndarray]:
        if self.pool == "graded":
            tab = self._graded_unit_table()
        else:
            tab = self._seed_unit_table()
        desens = np.array(self.desens_scales) * self.desens_volley_aps
        tab["desens_eps"] = 2.0 ** (1.0 - desens[tab["type"]])             # seed (39), per type
        tab["cost"] = tab["c0_gf"] * np.array(self.metabolic_rates_W_per_kg)[tab["type"]]
        for v in tab.values():
            v.setflags(write=False)
        return tab

    def _graded_unit_table(self) -> dict[str, np.ndarray]:
        parts = [self._graded_muscle(m) for m in (1, 2)]
        tab = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        tab["muscle"] = np.repeat(np.array([0, 1], dtype=np.int64), self.pool_units)
        l0 = np.array([self.l0_1_cm, self.l0_2_cm])[tab["muscle"]]
        tab["l0_cm"] = l0
        tab["b_cm_per_s"] = self.hill_b_per_l0 * l0                          # seed (20) text
        tab["k_sec0_gf_per_cm"] = np.array([
            k_sec0(k, c, b, tb) for k, c, b, tb in
            zip(tab["k_min"], tab["c0_gf"], tab["b_cm_per_s"], tab["tau_B_s"])])  # seed (34)
        return tab

    def _seed_unit_table(self) -> dict[str, np.ndarray]:
        muscle, typ, nfib = [], [], []
        for m in (1, 2):
            mix, n = self.mix(m), self.fibres(m)
            for t in range(3):
                muscle += [m - 1] * mix[t]
                typ += [t] * mix[t]
                nfib += [n[t]] * mix[t]
        kmin = [k_min_for(n, t, self.hill_a_gf) for n, t in zip(nfib, typ)]
        tab = {
            "muscle": np.array(muscle, dtype=np.int64),
            "type": np.array(typ, dtype=np.int64),
            "n_fibres": np.array(nfib, dtype=np.int64),
            "k_min": np.array(kmin, dtype=np.float64),
        }
        tab["c0_gf"] = self.hill_a_gf / tab["k_min"]                        # seed (24b)
        l0 = np.array([self.l0_1_cm, self.l0_2_cm])[tab["muscle"]]
        tab["l0_cm"] = l0
        tab["b_cm_per_s"] = self.hill_b_per_l0 * l0                          # seed (20) text
        tau_b = np.array([self.tau_B_S_ms, self.tau_B_FR_ms, self.tau_B_FF_ms]) * 1e-3
        tab["k_sec0_gf_per_cm"] = np.array([
            k_sec0(k, c, b, tau_b[t]) for k, c, b, t in
            zip(tab["k_min"], tab["c0_gf"], tab["b_cm_per_s"], typ)])        # seed (34)
        tau = np.array([self.tau_S_ms, self.tau_FR_ms, self.tau_FF_ms]) * 1e-3
        tab["tau_s"] = tau[tab["type"]]
        tab["tau_B_s"] = tau_b[tab["type"]]
        tab["size"] = tab["c0_gf"] / tab["c0_gf"].min()
        return tab

    @property
    def mu_muscle(self) -> np.ndarray:
        """``(n_mu,)`` int64: 0 for muscle 1, 1 for muscle 2 (read-only)."""
        return self._unit_table["muscle"]

    @property
    def mu_type(self) -> np.ndarray:
        """``(n_mu,)`` int64: 0 S, 1 FR, 2 FF (read-only)."""
        return self._unit_table["type"]

    @property
    def mu_n_fibres(self) -> np.ndarray:
        """``(n_mu,)`` int64 fibres per unit, (26), (25)."""
        return self._unit_table["n_fibres"]

    @property
    def mu_k_min(self) -> np.ndarray:
        """``(n_mu,)`` float64 k_min per unit [-], (24a)."""
        return self._unit_table["k_min"]

    @property
    def mu_c0_gf(self) -> np.ndarray:
        """``(n_mu,)`` float64 nominal C0 per unit [gf], (24b)."""
        return self._unit_table["c0_gf"]

    @property
    def mu_k_sec0_gf_per_cm(self) -> np.ndarray:
        """``(n_mu,)`` float64 K_SEC0 per unit [gf/cm], (34)."""
        return self._unit_table["k_sec0_gf_per_cm"]

    @property
    def mu_v_max_cm_per_s(self) -> np.ndarray:
        """``(n_mu,)`` float64 maximum shortening speed b/k_min [cm/s], (21)."""
        return self._unit_table["b_cm_per_s"] / self._unit_table["k_min"]

    @property
    def mu_size(self) -> np.ndarray:
        """``(n_mu,)`` float64 relative size (nominal C0 over the smallest unit's) [-]."""
        return self._unit_table["size"]

    @property
    def mu_tau_B_s(self) -> np.ndarray:
        """``(n_mu,)`` float64 Hill time constant tau_B of (34) [s]."""
        return self._unit_table["tau_B_s"]

    @property
    def mu_desens_eps(self) -> np.ndarray:
        """``(n_mu,)`` float64 eps of (39) per unit, ``2^(1 - desens_scale_type * n)``."""
        return self._unit_table["desens_eps"]

    @property
    def mu_cost(self) -> np.ndarray:
        """``(n_mu,)`` float64 metabolic weight of a pulse: C0_nom x type heat rate [gf W/kg]."""
        return self._unit_table["cost"]

    @property
    def mu_tau_s(self) -> np.ndarray:
        """``(n_mu,)`` float64 contraction time constant of (11)/(38) [s]."""
        return self._unit_table["tau_s"]

    # ------------------------------------------------------------- derived scalars
    @property
    def k_pec0_gf_per_cm(self) -> tuple[float, float]:
        """K_PEC0 of muscles 1 and 2 [gf/cm], (15c) with A_eff of (23a)."""
        return tuple(k_pec0(self.alpha_pec, self.beta_pec_gf_per_cm2, self.k_w, l0,
                            self.hill_a_gf) for l0 in (self.l0_1_cm, self.l0_2_cm))

    @property
    def max_force_gf(self) -> tuple[float, float]:
        """Sum of nominal C0 over each muscle's units [gf] (seed: ~ a/k_w = 16 g)."""
        c0, mus = self.mu_c0_gf, self.mu_muscle
        return (float(c0[mus == 0].sum()), float(c0[mus == 1].sum()))

    @property
    def L_com_m(self) -> float:
        """Pivot -> centre of mass [m]: (L1 + L4 - L3)/2 (seed, before (4c))."""
        return l_com(self.L1_m, self.L3_m, self.L4_m)

    @property
    def I_j_kgm2(self) -> float:
        """Moment of inertia about the pivot [kg m^2], seed-notes item 7."""
        return moment_of_inertia(self.mass_kg, self.L1_m, self.L3_m, self.L4_m, self.radius_m)

    @property
    def rho1(self) -> float:
        """(L2 - L1)/(L2 + L1), seed sec. V.C."""
        return (self.L2_m - self.L1_m) / (self.L2_m + self.L1_m)

    @property
    def rho3(self) -> float:
        """(L2 - L3)/(L2 + L3), seed sec. V.C."""
        return (self.L2_m - self.L3_m) / (self.L2_m + self.L3_m)

    @property
    def desens_eps(self) -> float:
        """eps of (39), 2^(1 - n) for n = desens_volley_aps (seed-notes item 1)."""
        return 2.0 ** (1 - self.desens_volley_aps)

    @property
    def obstacle_arm_resolved_m(self) -> float:
        """Pivot -> obstacle contact point [m]; the tip L1 + L4 when the field is None."""
        return self.L1_m + self.L4_m if self.obstacle_arm_m is None else self.obstacle_arm_m

    @property
    def peak_weight_torque_Nm(self) -> float:
        """m g L_com [N m], the weight torque (4c) at theta = pi/2."""
        return self.mass_kg * self.g_m_per_s2 * self.L_com_m

    @property
    def peak_muscle_torque_Nm(self) -> tuple[float, float]:
        """Upper bound of each muscle's torque (4a)/(4b) [N m]: arm * f * sum C0 (sin = 1)."""
        f1, f2 = self.max_force_gf
        k = self.force_multiplier * GF_TO_N
        return (self.L1_m * k * f1, self.L3_m * k * f2)

    # -------------------------------------------------------------- kernel arrays
    def kernel_arrays(self) -> PlantArrays:
        """The arrays of ``plant/layout.py`` for this parameter set.

        Computed once per parameter set and cached; each call returns fresh
        C-contiguous float64 copies (a caller may modify them freely).
        """
        pj, pmu, pm = self._kernel_master
        return PlantArrays(pj.copy(), pmu.copy(), pm.copy())

    @functools.cached_property
    def _kernel_master(self) -> PlantArrays:
        return build_kernel_arrays(self)
