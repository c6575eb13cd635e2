"""The MotorModel equations as a Numba fixed-step RK4 loop (benchmark baseline only).

Same vector field as :meth:`motorjax.motor.MotorModel.vector_field` for Hertz
bearings, written with scalar loops, and the same accelerometer: the seats'
static compliance in series with the contacts (``MotorModel.bearing_forces``, one
fixed-point pass) and the EM forces' share of the housing's left-out modes in the
output (``MotorModel.accelerometer``), whenever the model has them. Agreement is
checked by ``bench/steady_state.py`` before timing.
"""

import math

import numpy as np
from numba import njit, prange

from motorjax.motor import N_ROTOR


def pack(model):
    """Plain numpy arrays of a Hertz-bearing MotorModel."""
    r, h, e = model.rotor, model.housing, model.excitation
    res = h.residual_flexibility
    seats, arms = np.array(model.seat_nodes), np.array(model.armature_nodes)
    if model.seat_compliance:                       # R₀ at the seats, (2, 2, 2, 2)
        r_ss = np.asarray(res[0])[seats][:, :2][:, :, seats][:, :, :, :2]
    else:
        r_ss = np.zeros((2, 2, 2, 2))
    r_acc = (np.zeros((0, 3, len(arms), 3)) if res is None else    # R_p,acc,arm (P, 3, n_arm, 3)
             np.asarray(res)[:, model.accelerometer_node][:, :, arms])
    brg = []
    for b in model.bearings:
        alpha, gap = b.effective_angle_and_clearance()
        brg.append([float(b.stiffness), float(b.damping_time), b.width, math.cos(float(alpha)),
                    float(gap), float(b.cage_ratio()), b.n_balls])
    return dict(
        rotor=np.array([float(x) for x in (r.mass, r.cg_z, r.diametral_inertia, r.polar_inertia,
                                           r.unbalance_mass, r.unbalance_radius,
                                           r.unbalance_phase, r.unbalance_z)]),
        w=np.asarray(h.omega), zeta=np.asarray(h.zeta), shapes=np.asarray(h.shapes),
        part_y=np.asarray(h.participation[:, 1]), preload=np.asarray(model.suspension_preload()),
        seats=seats, arms=arms, seat_comp=bool(model.seat_compliance), r_ss=r_ss,
        r_acc=r_acc,
        acc_node=model.accelerometer_node, acc_dir=np.asarray(model.accelerometer_direction),
        brg=np.array(brg), bz=np.asarray(model.bearing_z),
        em_amp=np.asarray(e.amplitudes), em_order=np.array(e.orders, dtype=np.float64),
        em_tang=np.array(e.tangential),
        em_cph=np.cos(np.asarray(e.phases)), em_sph=np.sin(np.asarray(e.phases)),
        arm_c=np.cos(np.asarray(e.armature_angles)), arm_s=np.sin(np.asarray(e.armature_angles)),
        g=float(model.gravity),
        ramp=model.settings.ramp_s)


@njit(cache=True, fastmath=False)
def _ramp(t, ramp):
    if ramp > 0:
        x = min(max(t / ramp, 0.0), 1.0)
        return 0.5 * (1.0 - math.cos(math.pi * x))
    return 1.0


@njit(cache=True, fastmath=False)
def _contact(t, om, brg_b, dx, dy, vx, vy):
    """The force (fx, fy) on one inner ring for its deflection and rate."""
    k_b, tau, width, cos_a, gap, cage, nb = brg_b
    nb = int(nb)
    fx = 0.0
    fy = 0.0
    psi = cage * om * t
    cp, sp_ = math.cos(psi), math.sin(psi)
    # ball j at ψ + β_j; the rotation by 2π/N is applied recursively
    cb, sb = math.cos(math.pi / nb), math.sin(math.pi / nb)
    cs, ss = math.cos(2 * math.pi / nb), math.sin(2 * math.pi / nb)
    for j in range(nb):
        c, sn = cp * cb - sp_ * sb, sp_ * cb + cp * sb
        cb, sb = cb * cs - sb * ss, sb * cs + cb * ss
        d = cos_a * (dx * c + dy * sn) - gap
        rate = cos_a * (vx * c + vy * sn)
        z = d / width
        e = math.exp(-abs(z))
        sp = max(z, 0.0) + math.log1p(e)
        p = max(width * sp, width * 1e-12)
        sq = math.sqrt(p)
        sig = (1.0 if z >= 0 else e) / (1.0 + e)
        q = k_b * p * sq + tau * 1.5 * k_b * sq * sig * rate
        fx -= cos_a * q * c
        fy -= cos_a * q * sn
    return fx, fy


@njit(cache=True, fastmath=False)
def _vf(t, y, om, model, out):
    """dy/dt into ``out`` (``MotorModel.vector_field``); ``model``: :data:`_ARGS`' arrays."""
    (rotor, w, zeta, shapes, part_y, preload, seats, arms, seat_comp, r_ss, r_acc, acc_node,
     acc_dir, brg, bz, em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp) = model
    nm = w.shape[0]
    n = N_ROTOR + nm
    m, zg, i_d, i_p, mu, ru, phu, zu = rotor
    s = _ramp(t, ramp)
    gen = np.zeros(4)
    mf = np.zeros(nm)
    for k in range(nm):
        mf[k] = -g * part_y[k] + preload[k]
    delta = np.zeros((2, 2))
    rate = np.zeros((2, 2))
    for b in range(2):
        arm = bz[b] - zg
        delta[b, 0] = y[0] + y[3] * arm
        delta[b, 1] = y[1] - y[2] * arm
        rate[b, 0] = y[n + 0] + y[n + 3] * arm
        rate[b, 1] = y[n + 1] - y[n + 2] * arm
        for k in range(nm):
            for d in range(2):
                delta[b, d] -= shapes[seats[b], d, k] * y[N_ROTOR + k]
                rate[b, d] -= shapes[seats[b], d, k] * y[n + N_ROTOR + k]
    force = np.zeros((2, 2))
    for b in range(2):
        force[b, 0], force[b, 1] = _contact(t, om, brg[b], delta[b, 0], delta[b, 1],
                                            rate[b, 0], rate[b, 1])
    if seat_comp:                   # δ + R₀,ss f(δ), the rates unchanged
        moved = delta.copy()
        for b in range(2):
            for d in range(2):
                for b2 in range(2):
                    for d2 in range(2):
                        moved[b, d] += r_ss[b, d, b2, d2] * force[b2, d2]
        for b in range(2):
            force[b, 0], force[b, 1] = _contact(t, om, brg[b], moved[b, 0], moved[b, 1],
                                                rate[b, 0], rate[b, 1])
    for b in range(2):
        arm = bz[b] - zg
        fx, fy = force[b, 0], force[b, 1]
        gen[0] += fx
        gen[1] += fy
        gen[2] += -arm * fy
        gen[3] += arm * fx
        for k in range(nm):
            mf[k] -= shapes[seats[b], 0, k] * fx + shapes[seats[b], 1, k] * fy
    ph = om * t + phu
    fu = s * mu * ru * om * om
    ux, uy = fu * math.cos(ph), fu * math.sin(ph)
    arm = zu - zg
    gen[0] += ux
    gen[1] += uy
    gen[2] += -arm * uy
    gen[3] += arm * ux
    no = em_amp.shape[0]
    cn = np.empty(no)
    sn_ = np.empty(no)
    for o in range(no):
        cn[o] = math.cos(em_order[o] * om * t)
        sn_[o] = math.sin(em_order[o] * om * t)
    for a in range(arms.shape[0]):
        ca, sa = arm_c[a], arm_s[a]
        fx = 0.0
        fy = 0.0
        for o in range(no):
            mag = s * em_amp[o] * (cn[o] * em_cph[o, a] - sn_[o] * em_sph[o, a])
            if em_tang[o]:
                fx += -sa * mag
                fy += ca * mag
            else:
                fx += ca * mag
                fy += sa * mag
        for k in range(nm):
            mf[k] += shapes[arms[a], 0, k] * fx + shapes[arms[a], 1, k] * fy
    for i in range(n):
        out[i] = y[n + i]
    out[n + 0] = gen[0] / m
    out[n + 1] = gen[1] / m - g
    out[n + 2] = (gen[2] - i_p * om * y[n + 3]) / i_d
    out[n + 3] = (gen[3] + i_p * om * y[n + 2]) / i_d
    for k in range(nm):
        out[n + N_ROTOR + k] = mf[k] - 2.0 * zeta[k] * w[k] * y[n + N_ROTOR + k] \
            - w[k] * w[k] * y[N_ROTOR + k]


@njit(cache=True, fastmath=False)
def _accelerometer(t, y, om, model, work):
    """The accelerometer's acceleration at state y (``MotorModel.accelerometer``): the
    kept modes' plus the EM forces' share of the left-out modes,
    s · d·Σ_p (−1)^p R_p,acc,arm d^(2p+2)F/dt^(2p+2)."""
    (rotor, w, zeta, shapes, part_y, preload, seats, arms, seat_comp, r_ss, r_acc, acc_node,
     acc_dir, brg, bz, em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp) = model
    _vf(t, y, om, model, work)
    nm = w.shape[0]
    n = N_ROTOR + nm
    a = 0.0
    for k in range(nm):
        for d in range(3):
            a += acc_dir[d] * shapes[acc_node, d, k] * work[n + N_ROTOR + k]
    if r_acc.shape[0] == 0:
        return a
    s = _ramp(t, ramp)
    for p in range(r_acc.shape[0]):
        sign = -1.0 if p % 2 else 1.0
        for o in range(em_amp.shape[0]):
            wo = em_order[o] * om
            gain = (-(wo * wo)) ** (p + 1)
            co, so = math.cos(wo * t), math.sin(wo * t)
            for k in range(arms.shape[0]):
                mag = em_amp[o] * (co * em_cph[o, k] - so * em_sph[o, k]) * gain
                ca, sa = arm_c[k], arm_s[k]
                ex, ey = (-sa, ca) if em_tang[o] else (ca, sa)
                for d in range(3):
                    a += s * sign * acc_dir[d] * (r_acc[p, d, k, 0] * ex +
                                                  r_acc[p, d, k, 1] * ey) * mag
    return a


@njit(cache=True)
def simulate(y0, om, dt, n_settle, n_samples, dec, model):
    """RK4 at step dt; accelerometer every ``dec`` steps after ``n_settle`` steps."""
    ny = y0.shape[0]
    y = y0.copy()
    k1 = np.empty(ny)
    k2 = np.empty(ny)
    k3 = np.empty(ny)
    k4 = np.empty(ny)
    tmp = np.empty(ny)
    sig = np.empty(n_samples)
    total = n_settle + n_samples * dec
    for i in range(total):
        t = i * dt
        _vf(t, y, om, model, k1)
        for j in range(ny):
            tmp[j] = y[j] + 0.5 * dt * k1[j]
        _vf(t + 0.5 * dt, tmp, om, model, k2)
        for j in range(ny):
            tmp[j] = y[j] + 0.5 * dt * k2[j]
        _vf(t + 0.5 * dt, tmp, om, model, k3)
        for j in range(ny):
            tmp[j] = y[j] + dt * k3[j]
        _vf(t + dt, tmp, om, model, k4)
        for j in range(ny):
            y[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        done = i + 1 - n_settle
        if done > 0 and done % dec == 0:
            sig[done // dec - 1] = _accelerometer((i + 1) * dt, y, om, model, k1)
    return sig


_ARGS = ("rotor", "w", "zeta", "shapes", "part_y", "preload", "seats", "arms", "seat_comp",
         "r_ss", "r_acc", "acc_node", "acc_dir", "brg", "bz", "em_amp", "em_order", "em_tang",
         "em_cph", "em_sph", "arm_c", "arm_s", "g", "ramp")


def _model(p) -> tuple:
    return tuple(p[k] for k in _ARGS)


def run(p, y0, rpm, dt, n_settle, n_samples, dec):
    return simulate(np.asarray(y0), rpm * 2 * np.pi / 60, dt, n_settle, n_samples, dec,
                    _model(p))


@njit(cache=True, parallel=True)
def _sweep(y0, oms, dt, n_settle, n_samples, dec, model):
    """:func:`simulate` at every speed of ``oms``, the speeds shared over Numba's threads
    (``prange``)."""
    out = np.empty((oms.shape[0], n_samples))
    for i in prange(oms.shape[0]):
        out[i] = simulate(y0, oms[i], dt, n_settle, n_samples, dec, model)
    return out


def sweep(p, y0, rpms, dt, n_settle, n_samples, dec):
    """(n_rpm, n_samples) accelerometer signals, run in parallel (``numba.set_num_threads``)."""
    return _sweep(np.asarray(y0), np.asarray(rpms, dtype=float) * 2 * np.pi / 60, dt, n_settle,
                  n_samples, dec, _model(p))


def vector_field(p, rpm, n_y):
    """(t, y) ↦ dy/dt at ``rpm`` as a Python callable over the Numba kernel (solve_ivp's
    right-hand side); ``n_y`` the state's size."""
    om = rpm * 2 * np.pi / 60
    model = _model(p)
    out = np.empty(n_y)

    def f(t, y):
        _vf(t, y, om, model, out)
        return out.copy()
    return f
