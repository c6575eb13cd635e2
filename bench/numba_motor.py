"""The MotorModel equations as a Numba fixed-step RK4 loop (benchmark baseline only).

Same vector field as :meth:`motorjax.motor.MotorModel.vector_field` for Hertz
bearings, written with scalar loops; ``tests``-style agreement is checked by
``bench/steady_state.py`` before timing.
"""

import math

import numpy as np
from numba import njit, prange

from motorjax.motor import N_ROTOR


def pack(model):
    """Plain numpy arrays of a Hertz-bearing MotorModel."""
    r, h, e = model.rotor, model.housing, model.excitation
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
        seats=np.array(model.seat_nodes), arms=np.array(model.armature_nodes),
        acc_node=model.accelerometer_node, acc_dir=np.asarray(model.accelerometer_direction),
        brg=np.array(brg), bz=np.asarray(model.bearing_z),
        em_amp=np.asarray(e.amplitudes), em_order=np.array(e.orders, dtype=np.float64),
        em_tang=np.array(e.tangential),
        em_cph=np.cos(np.asarray(e.phases)), em_sph=np.sin(np.asarray(e.phases)),
        arm_c=np.cos(np.asarray(e.armature_angles)), arm_s=np.sin(np.asarray(e.armature_angles)),
        g=float(model.gravity),
        ramp=model.settings.ramp_s)


@njit(cache=True, fastmath=False)
def _vf(t, y, om, rotor, w, zeta, shapes, part_y, preload, seats, arms, brg, bz,
        em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp, out):
    nm = w.shape[0]
    n = N_ROTOR + nm
    m, zg, i_d, i_p, mu, ru, phu, zu = rotor
    s = 1.0
    if ramp > 0:
        x = min(max(t / ramp, 0.0), 1.0)
        s = 0.5 * (1.0 - math.cos(math.pi * x))
    gen = np.zeros(4)
    mf = np.zeros(nm)
    for k in range(nm):
        mf[k] = -g * part_y[k] + preload[k]
    for b in range(2):
        k_b, tau, width, cos_a, gap, cage, nb = brg[b]
        nb = int(nb)
        arm = bz[b] - zg
        dx = y[0] + y[3] * arm
        dy = y[1] - y[2] * arm
        vx = y[n + 0] + y[n + 3] * arm
        vy = y[n + 1] - y[n + 2] * arm
        for k in range(nm):
            dx -= shapes[seats[b], 0, k] * y[N_ROTOR + k]
            dy -= shapes[seats[b], 1, k] * y[N_ROTOR + k]
            vx -= shapes[seats[b], 0, k] * y[n + N_ROTOR + k]
            vy -= shapes[seats[b], 1, k] * y[n + N_ROTOR + k]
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


@njit(cache=True)
def simulate(y0, om, dt, n_settle, n_samples, dec, rotor, w, zeta, shapes, part_y, preload,
             seats, arms, acc_node, acc_dir, brg, bz, em_amp, em_order, em_tang, em_cph, em_sph,
             arm_c, arm_s, g, ramp):
    """RK4 at step dt; accelerometer every ``dec`` steps after ``n_settle`` steps."""
    ny = y0.shape[0]
    nm = w.shape[0]
    n = N_ROTOR + nm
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
        _vf(t, y, om, rotor, w, zeta, shapes, part_y, preload, seats, arms, brg, bz, em_amp,
            em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp, k1)
        for j in range(ny):
            tmp[j] = y[j] + 0.5 * dt * k1[j]
        _vf(t + 0.5 * dt, tmp, om, rotor, w, zeta, shapes, part_y, preload, seats, arms, brg,
            bz, em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp, k2)
        for j in range(ny):
            tmp[j] = y[j] + 0.5 * dt * k2[j]
        _vf(t + 0.5 * dt, tmp, om, rotor, w, zeta, shapes, part_y, preload, seats, arms, brg,
            bz, em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp, k3)
        for j in range(ny):
            tmp[j] = y[j] + dt * k3[j]
        _vf(t + dt, tmp, om, rotor, w, zeta, shapes, part_y, preload, seats, arms, brg, bz,
            em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp, k4)
        for j in range(ny):
            y[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        done = i + 1 - n_settle
        if done > 0 and done % dec == 0:
            _vf((i + 1) * dt, y, om, rotor, w, zeta, shapes, part_y, preload, seats, arms, brg,
                bz, em_amp, em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp, k1)
            a = 0.0
            for k in range(nm):
                for d in range(3):
                    a += acc_dir[d] * shapes[acc_node, d, k] * k1[n + N_ROTOR + k]
            sig[done // dec - 1] = a
    return sig


def run(p, y0, rpm, dt, n_settle, n_samples, dec):
    return simulate(np.asarray(y0), rpm * 2 * np.pi / 60, dt, n_settle, n_samples, dec,
                    p["rotor"], p["w"], p["zeta"], p["shapes"], p["part_y"], p["preload"],
                    p["seats"], p["arms"], p["acc_node"], p["acc_dir"], p["brg"], p["bz"],
                    p["em_amp"], p["em_order"], p["em_tang"], p["em_cph"], p["em_sph"],
                    p["arm_c"], p["arm_s"], p["g"], p["ramp"])


_ARGS = ("rotor", "w", "zeta", "shapes", "part_y", "preload", "seats", "arms", "acc_node",
         "acc_dir", "brg", "bz", "em_amp", "em_order", "em_tang", "em_cph", "em_sph", "arm_c",
         "arm_s", "g", "ramp")


@njit(cache=True, parallel=True)
def _sweep(y0, oms, dt, n_settle, n_samples, dec, rotor, w, zeta, shapes, part_y, preload,
           seats, arms, acc_node, acc_dir, brg, bz, em_amp, em_order, em_tang, em_cph, em_sph,
           arm_c, arm_s, g, ramp):
    """:func:`simulate` at every speed of ``oms``, the speeds shared over Numba's threads
    (``prange``)."""
    out = np.empty((oms.shape[0], n_samples))
    for i in prange(oms.shape[0]):
        out[i] = simulate(y0, oms[i], dt, n_settle, n_samples, dec, rotor, w, zeta, shapes,
                          part_y, preload, seats, arms, acc_node, acc_dir, brg, bz, em_amp,
                          em_order, em_tang, em_cph, em_sph, arm_c, arm_s, g, ramp)
    return out


def sweep(p, y0, rpms, dt, n_settle, n_samples, dec):
    """(n_rpm, n_samples) accelerometer signals, run in parallel (``numba.set_num_threads``)."""
    return _sweep(np.asarray(y0), np.asarray(rpms, dtype=float) * 2 * np.pi / 60, dt, n_settle,
                  n_samples, dec, *(p[k] for k in _ARGS))


def vector_field(p, rpm, n_y):
    """(t, y) ↦ dy/dt at ``rpm`` as a Python callable over the Numba kernel (solve_ivp's
    right-hand side); ``n_y`` the state's size."""
    om = rpm * 2 * np.pi / 60
    args = tuple(p[k] for k in _ARGS if k not in ("acc_node", "acc_dir"))
    out = np.empty(n_y)

    def f(t, y):
        _vf(t, y, om, *args, out)
        return out.copy()
    return f


def accelerometer(p, rpm, t, y):
    """The accelerometer signal at times ``t`` of states ``y`` (n_t, n_y), as
    :func:`simulate` samples it."""
    f = vector_field(p, rpm, y.shape[1])
    nm = p["w"].shape[0]
    n = N_ROTOR + nm
    return np.array([np.sum(p["acc_dir"][:, None] * p["shapes"][p["acc_node"]] *
                            f(ti, yi)[n + N_ROTOR:n + N_ROTOR + nm][None, :])
                     for ti, yi in zip(t, y)])
