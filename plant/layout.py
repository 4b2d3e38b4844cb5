"""Array layouts shared by the plant kernels and every kernel that calls them.

The plant is run from numba kernels on plain float64 arrays; this module names
the index of every field so that callers (the plant's own batch kernel, the
fused closed-loop kernel in ``neuroevo``) agree on one layout.  Fields are
documented with their units.  Muscle quantities are in the seed's units
(gram-force, cm, s); joint quantities are SI (rad, rad/s, N m, kg m^2).

Arrays (one individual):

- ``pj``   : ``(NPJ,)`` float64, joint / scalar parameters (``PJ_*``).
- ``pmu``  : ``(NPMU, n_mu)`` float64, per-motor-unit parameters (``PMU_*``),
  one row per field so that the step's unit loop reads contiguous rows and
  vectorises.
- ``pm``   : ``(2, NPM)`` float64, per-muscle parameters (``PM_*``).
- ``js``   : ``(NJS,)`` float64, joint state (``JS_*``), mutated by a step.
- ``ms``   : ``(NMS, n_mu)`` float64, motor-unit state (``MS_*``), mutated;
  one row per field, like ``pmu``.
- ``mo``   : ``(2, NMO)`` float64, per-muscle outputs of the last step (``MO_*``).
- ``sens`` : ``(N_SENS,)`` float64, afferent drive of the last step (``S_*``) [Hz].

Motor units are ordered muscle 1 then muscle 2, each muscle's units S, FR, FF.
"""

# ---- joint / scalar parameters pj ------------------------------------------
PJ_DT = 0          # plant step [s]
PJ_L1 = 1          # pivot -> muscle-1 insertion on the limb [m]
PJ_L2 = 2          # pivot -> muscle origins on the fixed bone [m]
PJ_L3 = 3          # pivot -> muscle-2 insertion behind the pivot [m]
PJ_L4 = 4          # muscle-1 insertion -> distal end of the limb [m]
PJ_MASS = 5        # limb mass [kg]
PJ_G = 6           # gravity [m/s^2]
PJ_LCOM = 7        # pivot -> centre of mass (L1 + L4 - L3)/2 [m]
PJ_IJ = 8          # moment of inertia about the pivot [kg m^2]
PJ_KS = 9          # joint spring stiffness K_s [N m/rad]
PJ_BS = 10         # joint spring damping B_s [N m s/rad]
PJ_CHI = 11        # spring zone width chi [rad]
PJ_FMULT = 12      # force multiplier f (41) [-]
PJ_GF_TO_N = 13    # 9.807e-3 N per gram-force
PJ_RHO1 = 14       # (L2 - L1)/(L2 + L1)
PJ_RHO3 = 15       # (L2 - L3)/(L2 + L3)
PJ_DESENS_EPS = 16  # eps of (39), resolved threshold z = 2 - eps - y
PJ_DPRIME_FD = 17  # 0: analytic D' (46)-(55); 1: finite-difference D'
PJ_FD_H = 18       # finite-difference step in theta [rad]
PJ_STOP0 = 19      # 1: mirror spring stop below chi near theta = 0 (addition)
PJ_OBS_ON = 20     # 1: obstacle present
PJ_OBS_ANGLE = 21  # obstacle contact angle [rad]
PJ_OBS_DIR = 22    # +1: obstacle occupies theta > angle; -1: theta < angle
PJ_OBS_K = 23      # obstacle stiffness [N m/rad]
PJ_OBS_B = 24      # obstacle damping [N m s/rad]
PJ_OBS_ARM = 25    # distance pivot -> contact point on the limb [m]
PJ_G_IA_V = 26     # Ia gain on lengthening velocity [Hz per (m/s)]
PJ_G_IA_L = 27     # Ia gain on stretch l - l0 [Hz/m]
PJ_G_IB = 28       # Ib (Golgi) gain on muscle force [Hz/N]
PJ_G_II = 29       # II gain on stretch l - l0 [Hz/m]
PJ_G_III = 30      # III gain on mean (l0 - x1)+ over units [Hz/m]
PJ_G_JOINT = 31    # joint receptor gain on |theta_dot| [Hz per rad/s]
PJ_G_NOC_PI = 32   # nociceptor near pi: gain on T_s of (1) [Hz/(N m)]
PJ_G_NOC_0 = 33    # nociceptor near 0: gain on (chi - theta)u(chi - theta) [Hz/rad]
PJ_G_CUT = 34      # cutaneous gain on contact force [Hz/N]
PJ_RATE_MAX = 35   # afferent rates are clipped to this [Hz]
NPJ = 36

# ---- per-motor-unit parameters pmu ------------------------------------------
PMU_MUSCLE = 0     # 0 for muscle 1, 1 for muscle 2
PMU_TYPE = 1       # 0 S, 1 FR, 2 FF
PMU_TAU = 2        # contraction time constant tau of (11)/(38) [s]
PMU_QDECAY = 3     # exp(-dt/tau) [-]
PMU_C0_NOM = 4     # nominal force constant C0 = a/k_min (24b) [gf]
PMU_KMIN = 5       # k_min (24a) [-]
PMU_KSEC0 = 6      # K_SEC0 (34) [gf/cm]
PMU_A = 7          # Hill a [gf]
PMU_B = 8          # Hill b = 0.2 l0 [cm/s]
PMU_L0 = 9         # resting length l0 of its muscle [cm]
PMU_ALPHA_S = 10   # SEC exponent alpha_s [1/cm]
NPMU = 11

# ---- per-muscle parameters pm -----------------------------------------------
PM_L0 = 0          # resting length [cm]
PM_KPEC0 = 1       # K_PEC0 (15c) [gf/cm]
PM_ALPHA = 2       # PEC exponent alpha (12) [-]
NPM = 3

# ---- joint state js -----------------------------------------------------------
JS_THETA = 0       # joint angle [rad]
JS_OMEGA = 1       # joint angular velocity [rad/s]
JS_STEP = 2        # steps taken so far (float, exact integer)
JS_LIMIT = 3       # 1.0 if the hard range limit acted on the last step
JS_CONTACT_F = 4   # obstacle contact force on the last step [N]
JS_TS = 5          # joint spring torque T_s (1) on the last step [N m]
JS_DPRIME = 6      # D' used on the last step [1/s^2]
JS_TORQUE_EXT = 7  # external torque on the last step [N m]
# geometry at the current theta, kept so the next step need not recompute it
JS_SPHI = 8        # sin(phi) (3a)
JS_CPHI = 9        # cos(phi)
JS_SPSI = 10       # sin(psi) (3b)
JS_CPSI = 11       # cos(psi)
JS_L1 = 12         # muscle-1 length (3c) [m]
JS_L2 = 13         # muscle-2 length (3d) [m]
JS_DL1 = 14        # dl1/dtheta (47c) [m/rad]
JS_DL2 = 15        # dl2/dtheta (47d) [m/rad]
JS_DPHI = 16       # dphi/dtheta (47a)
JS_DPSI = 17       # dpsi/dtheta (47b)
JS_STH = 18        # sin(theta), for the weight torque (4c)
JS_CTH = 19        # cos(theta)
NJS = 20

# ---- motor-unit state ms ---------------------------------------------------------
MS_QC = 0          # contractile force Q_C (38) [gf]
MS_X1 = 1          # contractile element length x1 [cm]
MS_X1DOT = 2       # x1 velocity from (32) of the last step [cm/s]
MS_C0 = 3          # current (desensitized) force constant C0 (40b) [gf]
MS_Y = 4           # desensitization first block y (39) [-]
MS_ZETA = 5        # desensitization second block zeta (40b) [-]
MS_TSEC = 6        # SEC tension T_SEC (37) of the last step [gf]
MS_P_PREV = 7      # p of the previous step (input of (39)) [0/1]
MS_REGION = 8      # branch of the last step (REGION_*)
MS_DTSEC = 9       # dT_SEC/dl of the last step [gf/cm] (for (48))
NMS = 10

REGION_INACTIVE = 0.0   # T_C == 0: x1 = l, no force (seed-notes item 8)
REGION_HILL = 1.0       # (32)-(35)
REGION_FAST = 2.0       # (36a): shortening faster than v
REGION_STRETCH = 3.0    # (36b): lengthening faster than 0.1 v
REGION_SLACK = 4.0      # x2 < 0 (seed-notes item 15)

# ---- per-muscle outputs mo -----------------------------------------------------
MO_LENGTH = 0      # muscle length l at the start of the step, l(theta_0) [m]
MO_VELOCITY = 1    # dl/dt at the end of the step [m/s]
MO_FORCE = 2       # muscle force F (41) used for the step [N]
MO_DFDL = 3        # dF/dl (48) [N/m]
NMO = 4

# ---- afferent drive sens [Hz], all >= 0 ------------------------------------------
S_IA1 = 0
S_IA2 = 1
S_IB1 = 2
S_IB2 = 3
S_II1 = 4
S_II2 = 5
S_III1 = 6
S_III2 = 7
S_JOINT_POS = 8    # joint receptor, theta_dot > 0
S_JOINT_NEG = 9    # joint receptor, theta_dot < 0
S_NOC_PI = 10      # nociceptor near theta = pi
S_NOC_0 = 11       # nociceptor near theta = 0
S_CUT = 12         # cutaneous contact
N_SENS = 13
SENSOR_NAMES = (
    "Ia_1", "Ia_2", "Ib_1", "Ib_2", "II_1", "II_2", "III_1", "III_2",
    "joint_pos", "joint_neg", "noci_pi", "noci_0", "cutaneous",
)
