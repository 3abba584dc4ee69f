"""An independent model of the four-axis SCARA, for the tests only.

The product writes the machine's equations as a 4 x 4 mass matrix over the arm, the hand and motor 4, with the
lift on its own (fmu_plant/model/scara4_dyn.c, derived by hand in docs/scara4.md). Here nothing of that is used:
each body's position and angle is written from the geometry, the Lagrangian is summed over the bodies, and
sympy forms Lagrange's equations in all eight coordinates at once. What the two share is only the machine's
description: its bodies, where they sit, which angle each turns with.
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = ["Scara4Lagrange"]

COORDINATES = ("theta1", "theta2", "z", "psi", "theta_m1", "theta_m2", "theta_m3", "theta_m4")


@functools.lru_cache(maxsize=1)
def _equations():
    """``M(q, P)``, ``rhs(q, w, u, F, Fz, P)`` and ``energy(q, w, P)`` as numpy functions (``P``: the parameters)."""
    import sympy as sp

    q = sp.symbols("q0:8")
    w = sp.symbols("w0:8")
    u = sp.symbols("u0:4")
    F = sp.symbols("F0:4")
    Fz = sp.Symbol("Fz")
    names = ("L E m1 c1 J1 m_e m2 c2 J2 m_w J_w m3 c3 J3 M_L J_L n1 n2 n3 n4 Jm1 Jm2 Jm3 Jm4 k1 k2 k3 k4 d1 d2 d3 "
             "d4 bm1 bm2 bm3 bm4 K1 K2 K3 K4 m_c lead J_s g").split()  # fmt: skip
    P = sp.symbols(names)
    p = dict(zip(names, P, strict=True))
    th1, th2, z, psi, tm1, tm2, tm3, tm4 = q
    t = sp.Symbol("t")
    # every coordinate as a function of time, to differentiate positions into velocities
    qt = [sp.Function(f"f{i}")(t) for i in range(8)]
    sub_t = dict(zip(q, qt, strict=True))

    def velocity(expr):
        """d(expr)/dt with the coordinates' rates as the symbols w."""
        d = sp.diff(expr.subs(sub_t), t)
        d = d.subs({sp.diff(qt[i], t): w[i] for i in range(8)})
        return d.subs({qt[i]: q[i] for i in range(8)})

    def planar(x, y):
        return sp.Matrix([x, y, z])

    elbow = planar(p["L"] * sp.cos(th1), p["L"] * sp.sin(th1))
    tip = elbow + sp.Matrix([p["L"] * sp.cos(th2), p["L"] * sp.sin(th2), 0])
    phi = (th1 + th2) / 2  # the bands keep the wrist housing pointing radially
    hand = phi + psi  # the hand turns on the housing by psi
    bodies = [  # (mass, centre of mass, inertia about it, the angle it turns with)
        (p["m_c"], sp.Matrix([0, 0, z]), 0, 0),
        (p["m1"], planar(p["c1"] * sp.cos(th1), p["c1"] * sp.sin(th1)), p["J1"], th1),
        (p["m_e"], elbow, 0, 0),
        (p["m2"], elbow + sp.Matrix([p["c2"] * sp.cos(th2), p["c2"] * sp.sin(th2), 0]), p["J2"], th2),
        (p["m_w"], tip, p["J_w"], phi),
        (p["m3"], tip + sp.Matrix([p["c3"] * sp.cos(hand), p["c3"] * sp.sin(hand), 0]), p["J3"], hand),
        (p["M_L"], tip + sp.Matrix([p["E"] * sp.cos(hand), p["E"] * sp.sin(hand), 0]), p["J_L"], hand),
    ]
    T = 0
    V = 0
    for m, r, J, angle in bodies:
        v = velocity(r)
        T += m * (v.T * v)[0] / 2 + J * velocity(sp.sympify(angle)) ** 2 / 2
        V += m * p["g"] * r[2]
    screw = p["lead"] / (2 * sp.pi)
    # the rotors: motors 1 .. 3 on the base, motor 4 in the wrist housing (its angle relative to the housing)
    T += (p["Jm1"] * w[4] ** 2 + p["Jm2"] * w[5] ** 2 + p["Jm3"] * w[6] ** 2) / 2
    T += p["Jm4"] * velocity(phi + tm4) ** 2 / 2
    T += p["J_s"] * (w[2] / screw) ** 2 / 2  # the screw turns z / p
    twist = [tm1 / p["n1"] - th1, tm2 / p["n2"] - th2, tm3 / p["n3"] - z / screw, tm4 / p["n4"] - psi]
    k = [p["k1"], p["k2"], p["k3"], p["k4"]]
    d = [p["d1"], p["d2"], p["d3"], p["d4"]]
    bm = [p["bm1"], p["bm2"], p["bm3"], p["bm4"]]
    K = [p["K1"], p["K2"], p["K3"], p["K4"]]
    V += sum(ki * e**2 / 2 for ki, e in zip(k, twist, strict=True))
    D = sum(di * velocity(e) ** 2 / 2 for di, e in zip(d, twist, strict=True))
    D += sum(bi * w[4 + i] ** 2 / 2 for i, bi in enumerate(bm))
    Q = [0, 0, -Fz, 0] + [K[i] * u[i] - F[i] for i in range(4)]

    qv, wv = sp.Matrix(q), sp.Matrix(w)
    M = sp.hessian(T, w)
    dT_dw = sp.Matrix([sp.diff(T, wi) for wi in w])
    mixed = dT_dw.jacobian(qv) * wv  # d/dt dT/dw without the accelerations
    grad = sp.Matrix([sp.diff(T - V, qi) - sp.diff(D, wi) for qi, wi in zip(q, w, strict=True)])
    rhs = sp.Matrix(Q) + grad - mixed
    args = (q, w, u, F, Fz, P)
    return (
        names,
        sp.lambdify((q, P), M, "numpy", cse=True),
        sp.lambdify(args, rhs, "numpy", cse=True),
        sp.lambdify((q, w, P), T + V, "numpy", cse=True),
    )


class Scara4Lagrange:
    """The four-axis machine from its Lagrangian: ``dx = f(x, u)`` for the 16 states (positions, then rates).

    Parameters
    ----------
    params : Scara4Params
        The machine's parameters (its friction levels are not used: Coulomb friction is an input ``F`` here).
    """

    def __init__(self, params) -> None:
        names, self._M, self._rhs, self._E = _equations()
        self.params = params
        self.P = tuple(float(getattr(params, n)) for n in names)

    def mass_matrix(self, x: np.ndarray) -> np.ndarray:
        return np.array(self._M(tuple(x[:8]), self.P), dtype=float)

    def deriv(self, x: np.ndarray, u, F=(0.0, 0.0, 0.0, 0.0), Fz: float = 0.0) -> np.ndarray:
        q, w = tuple(x[:8]), tuple(x[8:])
        r = np.array(self._rhs(q, w, tuple(u), tuple(F), Fz, self.P), dtype=float).ravel()
        return np.concatenate([x[8:], np.linalg.solve(self.mass_matrix(x), r)])

    def energy(self, x: np.ndarray) -> float:
        """Kinetic, elastic and gravitational energy [J] (zero height at z = 0)."""
        return float(self._E(tuple(x[:8]), tuple(x[8:]), self.P))

    def rk4(self, x: np.ndarray, u, h: float, n: int) -> np.ndarray:
        """``n`` RK4 steps of ``h`` with ``u`` held: the integrator of the product's plant, here in numpy."""
        x = np.array(x, dtype=float)
        for _ in range(n):
            k1 = self.deriv(x, u)
            k2 = self.deriv(x + 0.5 * h * k1, u)
            k3 = self.deriv(x + 0.5 * h * k2, u)
            k4 = self.deriv(x + h * k3, u)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x
