"""Planar rigid-body dynamics of the crawler vehicle (SPEC §11), integrated inside the VehicleDynamics FMU.

States: u, w (forward and lateral velocity of the shape centre O'', body frame y forward, x right),
ω (yaw rate, counter-clockwise), and the pose X, Y (of O'' in the world), ψ (heading of the body's y axis
from the world X axis, counter-clockwise). The centroid G lies S0 behind O''. Newton at G, Euler about G:

    m (u̇ + ω (w + ω S0)) = Fy
    m (ẇ + ω̇ S0 - ω u)  = Fx
    I_G ω̇              = Mz - S0 Fx          (Mz about O'', so the moment about G is Mz - S0 Fx)

with the ground forces (Fx, Fy, Mz) at O''. The velocities are integrated by the backward Euler method
on the full, non-smooth ground laws (:func:`step_nonlinear`; the laws of :mod:`turntrac.coupling`),
stable for any stiffness of the ideal thrust law and the regularised Coulomb laws.
"""

import math


def _solve3(p0, p1, p2, pb, q0, q1, q2, qb, s0, s1, s2, sb):
    """Solve a 3x3 linear system, given as its augmented rows (p0 p1 p2 | pb), (q0 q1 q2 | qb),
    (s0 s1 s2 | sb), by Gaussian elimination with partial pivoting (plain floats, unrolled)."""
    # column 0: the first row of largest |a_r0| is the pivot (swapped with the first row)
    if abs(q0) > abs(p0):
        if abs(s0) > abs(q0):
            p0, p1, p2, pb, s0, s1, s2, sb = s0, s1, s2, sb, p0, p1, p2, pb
        else:
            p0, p1, p2, pb, q0, q1, q2, qb = q0, q1, q2, qb, p0, p1, p2, pb
    elif abs(s0) > abs(p0):
        p0, p1, p2, pb, s0, s1, s2, sb = s0, s1, s2, sb, p0, p1, p2, pb
    if p0 == 0.0:
        raise ZeroDivisionError("singular vehicle system")
    f = q0 / p0
    q1, q2, qb = q1 - f * p1, q2 - f * p2, qb - f * pb
    f = s0 / p0
    s1, s2, sb = s1 - f * p1, s2 - f * p2, sb - f * pb
    # column 1
    if abs(s1) > abs(q1):
        q1, q2, qb, s1, s2, sb = s1, s2, sb, q1, q2, qb
    if q1 == 0.0:
        raise ZeroDivisionError("singular vehicle system")
    f = s1 / q1
    s2, sb = s2 - f * q2, sb - f * qb
    if s2 == 0.0:
        raise ZeroDivisionError("singular vehicle system")
    x2 = sb / s2
    x1 = (qb - q2 * x2) / q1
    return (pb - (p1 * x1 + p2 * x2)) / p0, x1, x2


def accelerations_rhs(v, F, m, S0):
    """Right-hand side of M v̇ = r: generalised forces including the gyroscopic terms, and its Jacobian
    in v = (u, w, ω) for fixed ground forces F = (Fx, Fy, Mz)."""
    u, w, om = v
    Fx, Fy, Mz = F
    r = (Fy - m * om * (w + om * S0), Fx + m * om * u, Mz - S0 * Fx)
    dr = ((0.0, -m * om, -m * (w + 2.0 * om * S0)),
          (m * om, 0.0, m * u),
          (0.0, 0.0, 0.0))
    return r, dr


def mass_matrix(m, I_G, S0):
    """M in M v̇ = r for v = (u, w, ω)."""
    return ((m, 0.0, 0.0), (0.0, m, m * S0), (0.0, 0.0, I_G))


def crawler_ground_speeds(u, omega, B):
    """Ground speeds (v_left, v_right) = u ∓ ω B/2 of the crawler centre lines [m/s]."""
    return u - 0.5 * B * omega, u + 0.5 * B * omega


def yaw_inertia_default(m, B, L):
    """Default yaw inertia about the centroid [kg·m²]: a uniform rectangle B x L, m (B² + L²)/12 (stated
    assumption: the paper gives none)."""
    return m * (B * B + L * L) / 12.0


def step_nonlinear(state, h, forces, m, I_G, S0, n_sub=1, tol=1e-11, max_iter=40):
    """Advance ``state`` = [u, w, ω, X, Y, ψ] by h [s] with the backward Euler method on the full
    (non-smooth) ground forces: ``forces(u, w, ω) -> ((Fx, Fy, Mz), J)`` for body velocities (u, w, ω),
    J the Jacobian ∂(Fx, Fy, Mz)/∂(u, w, ω) (rows indexable, as from :func:`turntrac.coupling.ground_forces`).

    Each sub-step solves M (v₊ - v)/h_s = r(v₊) by Newton's method with a backtracking line search
    (the regularised Coulomb laws are piecewise linear: a full Newton step from a saturated branch
    jumps over the kink). Newton stops when the update is below ``tol`` relative to the iterate (that
    last update is applied without evaluating the forces again). The laws are monotone, so the step is
    dissipative and stable however stiff they are. Returns the new state (a list).
    """
    _, _, _, X, Y, psi = state
    (M00, M01, M02), (M10, M11, M12), (M20, M21, M22) = mass_matrix(m, I_G, S0)
    s_m, s_I = 1.0 / m, 1.0 / I_G  # residual rows in velocity units
    hs = h / n_sub
    vu, vw, vo = state[0], state[1], state[2]
    sqrt = math.sqrt

    def residual(xu, xw, xo):
        """(the 3 residuals of the backward Euler equations at x, the force Jacobian, the Jacobian of r)."""
        F, J = forces(xu, xw, xo)
        (r0, r1, r2), dr = accelerations_rhs((xu, xw, xo), F, m, S0)
        du, dw, do = xu - vu, xw - vw, xo - vo
        return (M00 * du + M01 * dw + M02 * do - hs * r0, M10 * du + M11 * dw + M12 * do - hs * r1,
                M20 * du + M21 * dw + M22 * do - hs * r2, J, dr)

    for _ in range(n_sub):
        xu, xw, xo = vu, vw, vo
        e0, e1, e2, J, dr = residual(xu, xw, xo)
        for _ in range(max_iter):
            (Jx0, Jx1, Jx2), (Jy0, Jy1, Jy2), (Jm0, Jm1, Jm2) = J
            (d00, d01, d02), (d10, d11, d12), (d20, d21, d22) = dr
            # Newton matrix M - h_s (∂F/∂v + ∂r/∂v), the force rows in the order of M v̇ = r: Fy, Fx, Mz - S0 Fx
            du, dw, do = _solve3(M00 - hs * (Jy0 + d00), M01 - hs * (Jy1 + d01), M02 - hs * (Jy2 + d02), -e0,
                                 M10 - hs * (Jx0 + d10), M11 - hs * (Jx1 + d11), M12 - hs * (Jx2 + d12), -e1,
                                 M20 - hs * (Jm0 - S0 * Jx0 + d20), M21 - hs * (Jm1 - S0 * Jx1 + d21),
                                 M22 - hs * (Jm2 - S0 * Jx2 + d22), -e2)
            small = tol * (1.0 + max(abs(xu), abs(xw), abs(xo)))
            if abs(du) <= small and abs(dw) <= small and abs(do) <= small:
                xu, xw, xo = xu + du, xw + dw, xo + do  # converged (to round-off of the stiff laws)
                break
            n0, alpha = sqrt((e0 * s_m) ** 2 + (e1 * s_m) ** 2 + (e2 * s_I) ** 2), 1.0
            while True:  # backtracking: halve the step until the residual decreases
                tu, tw, to = xu + alpha * du, xw + alpha * dw, xo + alpha * do
                t0, t1, t2, J, dr = residual(tu, tw, to)
                if sqrt((t0 * s_m) ** 2 + (t1 * s_m) ** 2 + (t2 * s_I) ** 2) <= (1.0 - 1e-4 * alpha) * n0 \
                        or alpha < 1.0 / 1024:
                    break
                alpha *= 0.5
            xu, xw, xo, e0, e1, e2 = tu, tw, to, t0, t1, t2
        psi_new = psi + 0.5 * hs * (vo + xo)
        psi_mid = 0.5 * (psi + psi_new)
        um, wm = 0.5 * (vu + xu), 0.5 * (vw + xw)
        c, s = math.cos(psi_mid), math.sin(psi_mid)
        X += hs * (um * c + wm * s)
        Y += hs * (um * s - wm * c)
        psi = psi_new
        vu, vw, vo = xu, xw, xo
    return [vu, vw, vo, X, Y, psi]
