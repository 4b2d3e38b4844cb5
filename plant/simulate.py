"""Open-loop simulation of the plant: ``simulate`` and ``simulate_batch``.

Both run one numba kernel with ``prange`` over individuals around
``plant.step.plant_step``; ``simulate`` is the batch of one.  The kernel is
built twice from the same source, ``parallel=True`` (the default) and
``parallel=False`` (``parallel=False`` argument; for the bitwise-equality
test), both cached (``plant.jit.parallel_and_serial``), and the two agree bit for bit because individuals never interact.

Row ``k`` of every per-step array is the state after step ``k + 1``, i.e. at
time ``(k + 1) dt``; ``force`` is the force used during that step (computed at
the step's start angle, as the seed's scheme does).
"""

from dataclasses import dataclass

import numba
import numpy as np

from plant.layout import (
    JS_CONTACT_F, JS_LIMIT, JS_OMEGA, JS_THETA, MO_FORCE, MO_LENGTH, MO_VELOCITY,
    MS_C0, MS_QC, MS_REGION, MS_TSEC, MS_X1, N_SENS, NJS, NMO, NMS, SENSOR_NAMES,
)
from plant.jit import parallel_and_serial
from plant.step import plant_init, plant_step


@dataclass(frozen=True)
class Trajectory:
    """Per-step record of one simulation (or a batch: leading ``n_pop`` axis).

    Shapes are for one individual; ``simulate_batch`` prepends ``n_pop``.

    - ``time``: ``(n_steps,)`` end time of each step [s]
    - ``theta``: ``(n_steps,)`` joint angle [rad]
    - ``omega``: ``(n_steps,)`` joint angular velocity [rad/s]
    - ``length``: ``(n_steps, 2)`` muscle lengths [m]
    - ``velocity``: ``(n_steps, 2)`` muscle length rates dl/dt [m/s]
    - ``force``: ``(n_steps, 2)`` muscle forces F (41) [N]
    - ``c0``: ``(n_steps, n_mu)`` force constant C0 (40b) [gf]
    - ``q_c``: ``(n_steps, n_mu)`` contractile force Q_C (38) [gf]
    - ``x1``: ``(n_steps, n_mu)`` contractile element length [cm]
    - ``t_sec``: ``(n_steps, n_mu)`` SEC tension (37) [gf]
    - ``region``: ``(n_steps, n_mu)`` branch taken (``plant.layout.REGION_*``)
    - ``sensory``: ``(n_steps, N_SENS)`` afferent drives [Hz], columns ``SENSOR_NAMES``
    - ``limit``: ``(n_steps,)`` bool, the hard range limit acted (addition)
    - ``contact_force``: ``(n_steps,)`` obstacle contact force [N]
    """

    time: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    length: np.ndarray
    velocity: np.ndarray
    force: np.ndarray
    c0: np.ndarray
    q_c: np.ndarray
    x1: np.ndarray
    t_sec: np.ndarray
    region: np.ndarray
    sensory: np.ndarray
    limit: np.ndarray
    contact_force: np.ndarray

    sensor_names = SENSOR_NAMES

    def afferent(self, name):
        """The drive of one afferent channel by name (e.g. ``"Ia_1"``) [Hz]."""
        return self.sensory[..., SENSOR_NAMES.index(name)]

    def __getitem__(self, i):
        """Individual ``i`` of a batch trajectory."""
        return Trajectory(**{k: (v if k == "time" else v[i]) for k, v in self.__dict__.items()})


def _batch_impl(pj, pmu, pm, pulses, theta0, omega0, ext, js, ms, mo, sens, pbuf, rec_units,
                o_theta, o_omega, o_len, o_vel, o_force, o_c0, o_qc, o_x1, o_tsec,
                o_region, o_sens, o_limit, o_contact):
    n_pop = pulses.shape[0]
    n_steps = pulses.shape[1]
    n_mu = pulses.shape[2]
    for i in numba.prange(n_pop):
        jsi = js[i]
        msi = ms[i]
        moi = mo[i]
        si = sens[i]
        pb = pbuf[i]
        plant_init(pj, pmu, pm, theta0[i], omega0[i], jsi, msi, moi, si)
        for t in range(n_steps):
            # copied into a row made once per individual: a view pulses[i, t]
            # per step would cost an atomic incref/decref pair per step
            for u in range(n_mu):
                pb[u] = pulses[i, t, u]
            plant_step(pj, pmu, pm, jsi, msi, moi, si, pb, ext[i, t])
            o_theta[i, t] = jsi[JS_THETA]
            o_omega[i, t] = jsi[JS_OMEGA]
            o_limit[i, t] = jsi[JS_LIMIT] != 0.0
            o_contact[i, t] = jsi[JS_CONTACT_F]
            for m in range(2):
                o_len[i, t, m] = moi[m, MO_LENGTH]
                o_vel[i, t, m] = moi[m, MO_VELOCITY]
                o_force[i, t, m] = moi[m, MO_FORCE]
            for k in range(N_SENS):
                o_sens[i, t, k] = si[k]
            if rec_units:
                for u in range(n_mu):
                    o_c0[i, t, u] = msi[MS_C0, u]
                    o_qc[i, t, u] = msi[MS_QC, u]
                    o_x1[i, t, u] = msi[MS_X1, u]
                    o_tsec[i, t, u] = msi[MS_TSEC, u]
                    o_region[i, t, u] = np.int8(msi[MS_REGION, u])


_batch_parallel, _batch_serial = parallel_and_serial(_batch_impl)


def _as_pop(x, n_pop, name):
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n_pop, float(a))
    if a.shape != (n_pop,):
        raise ValueError(f"{name}: expected a scalar or shape ({n_pop},), got {a.shape}")
    return np.ascontiguousarray(a)


def simulate_batch(params, pulses, theta0, omega0=0.0, ext_torque=None, *,
                   record_units=True, parallel=True):
    """Simulate a population open-loop.

    ``pulses``: ``(n_pop, n_steps, n_mu)`` bool/0-1, units ordered muscle 1 then
    muscle 2, each S, FR, FF.  ``theta0`` [rad], ``omega0`` [rad/s]: scalars or
    ``(n_pop,)``.  ``ext_torque``: ``None``, ``(n_steps,)`` or
    ``(n_pop, n_steps)`` [N m, counterclockwise].  ``record_units=False`` skips
    the per-unit arrays (they come back with a length-1 step axis).
    Returns a batch ``Trajectory`` (leading ``n_pop`` axis).
    """
    pulses = np.asarray(pulses)
    if pulses.ndim != 3 or pulses.shape[2] != params.n_mu:
        raise ValueError(f"pulses: expected shape (n_pop, n_steps, {params.n_mu}), got {pulses.shape}")
    if pulses.dtype == np.bool_:
        p8 = np.ascontiguousarray(pulses).view(np.uint8)  # numpy bools are bytes 0/1: no copy
    else:
        p8 = np.ascontiguousarray(pulses.astype(np.uint8) if pulses.dtype != np.uint8 else pulses)
        if p8.size and p8.max() > 1:
            raise ValueError("pulses: values must be 0 or 1")
    n_pop, n_steps, n_mu = p8.shape
    th0 = _as_pop(theta0, n_pop, "theta0")
    om0 = _as_pop(omega0, n_pop, "omega0")
    if not (np.all(np.isfinite(th0)) and np.all((th0 >= 0.0) & (th0 <= np.pi))):
        raise ValueError("theta0: must lie in [0, pi] rad")
    if not np.all(np.isfinite(om0)):
        raise ValueError("omega0: must be finite")
    if ext_torque is None:
        ext = np.zeros((n_pop, n_steps))
    else:
        e = np.asarray(ext_torque, dtype=np.float64)
        if e.shape == (n_steps,):
            e = np.broadcast_to(e, (n_pop, n_steps))
        if e.shape != (n_pop, n_steps):
            raise ValueError(f"ext_torque: expected ({n_steps},) or ({n_pop}, {n_steps}), got {e.shape}")
        ext = np.ascontiguousarray(e)
    pj, pmu, pm = params.kernel_arrays()
    js = np.zeros((n_pop, NJS))
    ms = np.zeros((n_pop, NMS, n_mu))
    mo = np.zeros((n_pop, 2, NMO))
    sens = np.zeros((n_pop, N_SENS))
    pbuf = np.zeros((n_pop, n_mu), dtype=np.uint8)
    nu = n_steps if record_units else 1
    unit_array = np.empty if record_units else np.zeros
    out = dict(
        theta=np.empty((n_pop, n_steps)), omega=np.empty((n_pop, n_steps)),
        length=np.empty((n_pop, n_steps, 2)), velocity=np.empty((n_pop, n_steps, 2)),
        force=np.empty((n_pop, n_steps, 2)),
        # the kernel writes every element of the per-unit arrays when it
        # records them (np.empty: no 264 MB memset at the default size), and
        # none when it does not (then they are the documented zeros)
        c0=unit_array((n_pop, nu, n_mu)), q_c=unit_array((n_pop, nu, n_mu)),
        x1=unit_array((n_pop, nu, n_mu)), t_sec=unit_array((n_pop, nu, n_mu)),
        region=unit_array((n_pop, nu, n_mu), dtype=np.int8),
        sensory=np.empty((n_pop, n_steps, N_SENS)),
        limit=np.empty((n_pop, n_steps), dtype=np.bool_),
        contact_force=np.empty((n_pop, n_steps)),
    )
    kernel = _batch_parallel if parallel else _batch_serial
    kernel(pj, pmu, pm, p8, th0, om0, ext, js, ms, mo, sens, pbuf, bool(record_units),
           out["theta"], out["omega"], out["length"], out["velocity"], out["force"],
           out["c0"], out["q_c"], out["x1"], out["t_sec"], out["region"],
           out["sensory"], out["limit"], out["contact_force"])
    time = (np.arange(n_steps) + 1.0) * params.dt_s
    return Trajectory(time=time, **out)


def simulate(params, pulses, theta0, omega0=0.0, ext_torque=None, *, parallel=True):
    """Simulate one limb open-loop: ``pulses`` ``(n_steps, n_mu)`` -> ``Trajectory``."""
    pulses = np.asarray(pulses)
    if pulses.ndim != 2:
        raise ValueError(f"pulses: expected shape (n_steps, {params.n_mu}), got {pulses.shape}")
    ext = None if ext_torque is None else np.asarray(ext_torque, dtype=np.float64)[None, :]
    traj = simulate_batch(params, pulses[None], float(theta0), float(omega0), ext, parallel=parallel)
    return traj[0]
