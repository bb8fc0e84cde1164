"""The mechanics of the planar ROLLERBLADER, derived symbolically from its geometry.

Nothing here is typed in: the blade positions come from the frames of
``docs/conventions.md``; the Lagrangian, the mass matrix and the constraint one-forms are
differentiated from them with SymPy. The numeric kernels are generated from these
expressions once (see :mod:`rollerblader.model.codegen`), so SymPy never runs on the
simulation's hot path.

Conventions (docs/conventions.md, Geometry):
    q = (x, y, theta, gamma1, d1, gamma2, d2); pivots at body (0, +b) and (0, -b);
    w1 = R(theta + gamma1) (0, 1), w2 = R(theta + gamma2) (0, -1);
    blade i at B_i = O + R(theta) c_i + d_i w_i, rolling along J w_i, axle along w_i.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from ..modes import MODE_BLADES, MODES  # noqa: F401  (the one table of modes)

Q_SYMBOLS = "x y theta gamma1 d1 gamma2 d2"
PARAM_SYMBOLS = "M Ic Ip m b"


@dataclass(frozen=True)
class Symbols:
    """The SymPy symbols of the model.

    Parameters
    ----------
    q : tuple of sympy.Symbol
        Configuration (x, y, theta, gamma1, d1, gamma2, d2).
    qd : tuple of sympy.Symbol
        Its time derivatives.
    params : tuple of sympy.Symbol
        Robot parameters (M, Ic, Ip, m, b).
    xi : tuple of sympy.Symbol
        Body velocity (xi_x, xi_y, xi_theta).
    """
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    params: tuple[sp.Symbol, ...]
    xi: tuple[sp.Symbol, ...]  # body velocity (xi_x, xi_y, xi_theta)

    @property
    def r(self):
        return self.q[3:]

    @property
    def rd(self):
        return self.qd[3:]


@cache
def symbols() -> Symbols:
    q = sp.symbols(Q_SYMBOLS, real=True)
    qd = sp.symbols(" ".join(n + "dot" for n in Q_SYMBOLS.split()), real=True)
    params = sp.symbols(PARAM_SYMBOLS, positive=True)
    xi = sp.symbols("xi_x xi_y xi_theta", real=True)
    return Symbols(q, qd, params, xi)


def rot(a) -> sp.Matrix:
    """The planar rotation matrix R(a).

    Parameters
    ----------
    a : sympy.Expr
        The angle [rad].
    """
    return sp.Matrix([[sp.cos(a), -sp.sin(a)], [sp.sin(a), sp.cos(a)]])


J = sp.Matrix([[0, -1], [1, 0]])


@cache
def geometry() -> dict[str, object]:
    """World-frame points and leg directions as functions of q."""
    s = symbols()
    x, y, th, g1, d1, g2, d2 = s.q
    b = s.params[4]
    O = sp.Matrix([x, y])
    c1, c2 = sp.Matrix([0, b]), sp.Matrix([0, -b])
    w1 = rot(th + g1) * sp.Matrix([0, 1])
    w2 = rot(th + g2) * sp.Matrix([0, -1])
    P1, P2 = O + rot(th) * c1, O + rot(th) * c2
    B1, B2 = P1 + d1 * w1, P2 + d2 * w2
    return {"O": O, "pivots": (P1, P2), "axles": (w1, w2), "blades": (B1, B2),
            "rolling": (J * w1, J * w2)}


def _velocity(point: sp.Matrix) -> sp.Matrix:
    s = symbols()
    return point.jacobian(sp.Matrix(s.q)) * sp.Matrix(s.qd)


@cache
def lagrangian() -> sp.Expr:
    """L = kinetic energy of platform, leg links and blade point masses (no potential)."""
    s = symbols()
    M, Ic, Ip, m, _ = s.params
    xd, yd, thd, g1d, _, g2d, _ = s.qd
    B1, B2 = geometry()["blades"]
    v1, v2 = _velocity(B1), _velocity(B2)
    L = (M * (xd**2 + yd**2) / 2 + Ic * thd**2 / 2
         + Ip * ((thd + g1d) ** 2 + (thd + g2d) ** 2) / 2
         + m * (v1.dot(v1) + v2.dot(v2)) / 2)
    return sp.expand(L)


@cache
def mass_matrix() -> sp.Matrix:
    """World-frame mass matrix M(q) with L = 1/2 qdot^T M(q) qdot (7 x 7)."""
    s = symbols()
    L = lagrangian()
    qd = sp.Matrix(s.qd)
    H = sp.hessian(L, qd)
    return H.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))


@cache
def constraint_forms() -> sp.Matrix:
    """Rows omega_i(q) with v_Bi . w_i = omega_i(q) qdot: the blades' no-slip one-forms."""
    s = symbols()
    B = geometry()["blades"]
    w = geometry()["axles"]
    rows = []
    for Bi, wi in zip(B, w, strict=True):
        vi = _velocity(Bi)
        expr = sp.expand(vi.dot(wi))
        rows.append([sp.trigsimp(sp.expand(expr).coeff(qdk)) for qdk in s.qd])
    return sp.Matrix(rows)


def _at_body(expr):
    """Evaluate a q-dependent expression in the body frame (theta = 0, x = y = 0)."""
    s = symbols()
    return expr.subs({s.q[0]: 0, s.q[1]: 0, s.q[2]: 0})


@cache
def body_mass_matrix() -> sp.Matrix:
    """Mass matrix in the coordinates (xi, rdot): the reduced Lagrangian's (7 x 7).

    By SE(2) invariance it is the world matrix at theta = 0 (where the group velocity
    equals the body velocity); it depends on the shape r only.
    """
    return _at_body(mass_matrix()).applyfunc(sp.simplify)


@cache
def body_constraints() -> sp.Matrix:
    """The constraint rows in (xi, rdot) coordinates: (2 x 7), functions of r only."""
    return _at_body(constraint_forms()).applyfunc(sp.simplify)


@cache
def fibre_basis(mode: str) -> sp.Matrix:
    """A basis of the constrained fibre distribution S_q as body twists (3 x k).

    * ``both``: the cross product of the two constraint rows' group parts,
      (b sin(g1+g2), 2 b sin g1 sin g2, sin(g1-g2)): the twist of a rotation about the
      intersection of the axle lines, scaled by a factor that stays finite when they are
      parallel (then it is a translation along the common rolling direction). It vanishes
      only where the axle lines coincide (the singular configurations).
    * ``left``/``right``: p1 along the rolling direction (cos g, sin g, 0); p2 the rotation
      about the contact point (a unit angular rate about B_i).
    * ``none``: the body axes.
    """
    s = symbols()
    if mode == "none":
        return sp.eye(3)
    A = body_constraints()[:, :3]
    if mode == "both":
        z = A[0, :].T.cross(A[1, :].T)
        return sp.Matrix([sp.simplify(sp.expand_trig(sp.trigsimp(e))) for e in z])
    blade = 0 if mode == "left" else 1
    g = s.r[2 * blade]
    B = _at_body(geometry()["blades"][blade])
    roll = sp.Matrix([sp.cos(g), sp.sin(g), 0])
    spin = sp.Matrix([B[1], -B[0], 1])  # v_O = -omega J B for a unit rotation about B
    Z = sp.Matrix.hstack(roll, spin).applyfunc(sp.simplify)
    return Z
