"""Blade-element kinematics and section loads for one rotor: the hot loop (DESIGN.md §5.2).

Each blade is rigid, flapping by beta about a hinge at radius e. Blade motion is written in the
mirrored hub frame H' (y' = rotation * y_h), where every rotor turns counter-clockwise, so one
formula serves both rotation signs (DESIGN.md §4); results are mapped to B at once.
With psi the azimuth, a = e + (r - e) cos(beta), h = (r - e) sin(beta), d the sweep offset:

    x = x_hub + a e_r - d e_t + h e_z                      (unit vectors e_r, e_t, e_z in B)
    v = (a' + d Omega) e_r + a Omega e_t + h' e_z
    acc = (a'' - a Omega^2) e_r + (2 a' + d Omega) Omega e_t + h'' e_z   (constant Omega)

Section aerodynamics (Johnson, *Rotorcraft Aeromechanics*, §6.2; Leishman, *Principles of
Helicopter Aerodynamics*, §3.3): with u the air velocity at the element relative to the blade,
U_T = -u.e_t (tangential, positive onto the leading edge) and U_P = -u.e_n (normal, positive
down through the disk), phi = atan2(U_P, U_T), alpha = theta - phi, U^2 = U_T^2 + U_P^2, M = U/c,

    L = 1/2 rho U^2 c c_l(alpha, M),  D = 1/2 rho U^2 c c_d(alpha, M)
    F_n = (L U_T - D U_P)/U  (along e_n),   F_t = -(L U_P + D U_T)/U  (along e_t)

Every quadrant of (U_T, U_P) is handled by atan2 and the full-circle airfoil tables
(reversed flow on the retreating side, windmill states). The radial component of u is ignored
(independence principle for unswept sections).
"""
from __future__ import annotations

import math

from numba import njit

from .airfoil import lookup


@njit(cache=True)
def blade_elements(psi, beta, dbeta, ddbeta, theta, r, dr, chord, dsw, af_idx, e, omega, s,
                   R_bh, x_hub, v_air_b, omega_b, v_ind, rho, c_sound, cl_tab, cd_tab,
                   x_out, v_out, a_out, f_out, lift_out, drag_out, alpha_out, mach_out,
                   flap_moment):
    """Kinematics and loads of every element.

    Inputs: psi, beta, dbeta, ddbeta [blade]; theta [blade, element]; r, dr, chord, dsw, af_idx
    [element]; R_bh [3, 3] (hub -> body); x_hub, v_air_b, omega_b [3]; v_ind [blade, element, 3]
    (induced velocity in B); cl_tab, cd_tab [airfoil, alpha, mach].
    Outputs (filled): x_out, v_out, a_out [blade, element, 3] element position relative to the
    body origin, velocity and acceleration relative to the body, in B; f_out [blade, element, 3]
    aerodynamic force per span ON THE BLADE in B; lift_out (along z_h), drag_out (in plane,
    opposing rotation), alpha_out, mach_out [blade, element]; flap_moment [blade] aerodynamic
    moment about the flap hinge (positive flapping up).
    """
    nb = psi.shape[0]
    ne = r.shape[0]
    mx0, mx1, mx2 = R_bh[0, 0], R_bh[1, 0], R_bh[2, 0]
    my0, my1, my2 = s * R_bh[0, 1], s * R_bh[1, 1], s * R_bh[2, 1]
    mz0, mz1, mz2 = R_bh[0, 2], R_bh[1, 2], R_bh[2, 2]
    for q in range(nb):
        cp, sp = math.cos(psi[q]), math.sin(psi[q])
        er0, er1, er2 = cp * mx0 + sp * my0, cp * mx1 + sp * my1, cp * mx2 + sp * my2
        et0, et1, et2 = -sp * mx0 + cp * my0, -sp * mx1 + cp * my1, -sp * mx2 + cp * my2
        cb, sb = math.cos(beta[q]), math.sin(beta[q])
        bd, bdd = dbeta[q], ddbeta[q]
        en0, en1, en2 = -sb * er0 + cb * mz0, -sb * er1 + cb * mz1, -sb * er2 + cb * mz2
        mflap = 0.0
        for j in range(ne):
            le = r[j] - e
            a = e + le * cb
            h = le * sb
            ad = -le * sb * bd
            hd = le * cb * bd
            add = -le * (cb * bd * bd + sb * bdd)
            hdd = le * (-sb * bd * bd + cb * bdd)
            d = dsw[j]
            cr = a
            ct = -d
            ch = h
            x0 = x_hub[0] + cr * er0 + ct * et0 + ch * mz0
            x1 = x_hub[1] + cr * er1 + ct * et1 + ch * mz1
            x2 = x_hub[2] + cr * er2 + ct * et2 + ch * mz2
            vr, vt, vz = ad + d * omega, a * omega, hd
            v0 = vr * er0 + vt * et0 + vz * mz0
            v1 = vr * er1 + vt * et1 + vz * mz1
            v2 = vr * er2 + vt * et2 + vz * mz2
            ar, at, az = add - a * omega * omega, (2.0 * ad + d * omega) * omega, hdd
            x_out[q, j, 0], x_out[q, j, 1], x_out[q, j, 2] = x0, x1, x2
            v_out[q, j, 0], v_out[q, j, 1], v_out[q, j, 2] = v0, v1, v2
            a_out[q, j, 0] = ar * er0 + at * et0 + az * mz0
            a_out[q, j, 1] = ar * er1 + at * et1 + az * mz1
            a_out[q, j, 2] = ar * er2 + at * et2 + az * mz2
            # air velocity relative to the element: free stream at the point (body rates),
            # plus induced velocity, minus blade motion
            w0 = omega_b[1] * x2 - omega_b[2] * x1
            w1 = omega_b[2] * x0 - omega_b[0] * x2
            w2 = omega_b[0] * x1 - omega_b[1] * x0
            u0 = v_air_b[0] - w0 + v_ind[q, j, 0] - v0
            u1 = v_air_b[1] - w1 + v_ind[q, j, 1] - v1
            u2 = v_air_b[2] - w2 + v_ind[q, j, 2] - v2
            ut = -(u0 * et0 + u1 * et1 + u2 * et2)
            up = -(u0 * en0 + u1 * en1 + u2 * en2)
            uu = math.sqrt(ut * ut + up * up)
            alpha = theta[q, j] - math.atan2(up, ut)
            mach = uu / c_sound
            cl, cd = lookup(cl_tab, cd_tab, af_idx[j], alpha, mach)
            qdyn = 0.5 * rho * uu * chord[j]       # times U gives force per span / coefficient
            fn = qdyn * (cl * ut - cd * up)
            ft = -qdyn * (cl * up + cd * ut)
            f0 = fn * en0 + ft * et0
            f1 = fn * en1 + ft * et1
            f2 = fn * en2 + ft * et2
            f_out[q, j, 0], f_out[q, j, 1], f_out[q, j, 2] = f0, f1, f2
            lift_out[q, j] = f0 * mz0 + f1 * mz1 + f2 * mz2
            drag_out[q, j] = -ft
            alpha_out[q, j] = alpha - 2.0 * math.pi * math.floor((alpha + math.pi) / (2.0 * math.pi))
            mach_out[q, j] = mach
            mflap += le * fn * dr[j]
        flap_moment[q] = mflap
