"""The mechanics of the ROLLERBLADER with steerable blades, derived from the same geometry.

Blade i may be turned about the vertical by a steering angle delta_i from the fixed blade
(the paper's phi_i = pi/2 + delta_i; docs/steering.md, Convention). Its axle then lies along
a_i = R(delta_i) w_i and it rolls along J a_i; delta > 0 turns it counter-clockwise seen
from above, for either blade. The steering angles are two more shape variables (actuated):

    q = (x, y, theta, gamma1, d1, gamma2, d2, delta1, delta2),  r = q[3:].

Nothing is typed in. This module takes the base model's geometry, Lagrangian and
differentiation from :mod:`rollerblader.model.symbolic` and changes only what steering
changes:

* the Lagrangian gains each blade's rotation about the vertical, at the world rate
  theta' + gamma_i' + delta_i', with the rotational inertia Ib:
  L = L_base + Ib/2 [(theta' + gamma1' + delta1')^2 + (theta' + gamma2' + delta2')^2];
  the contact points do not move with delta (the blade turns about its contact point);
* the no-slip constraint of blade i is v_Bi . a_i = 0 (differentiated from B_i and a_i);
* the fibre bases, the connection and the momentum equation follow as in the base model
  (:func:`rollerblader.model.equations.reduce_mode`, the same code).

With delta = 0 and Ib = 0 every expression reduces to the base model's
(tests/steering/test_symbolic.py checks it entry by entry).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp

from . import symbolic as S

STEER_SYMBOLS = "delta1 delta2"


@dataclass(frozen=True)
class SteerSymbols:
    """The SymPy symbols of the steerable model.

    Parameters
    ----------
    q : tuple of sympy.Symbol
        Configuration (x, y, theta, gamma1, d1, gamma2, d2, delta1, delta2).
    qd : tuple of sympy.Symbol
        Its time derivatives.
    params : tuple of sympy.Symbol
        Robot parameters (M, Ic, Ip, m, b, Ib).
    xi : tuple of sympy.Symbol
        Body velocity (xi_x, xi_y, xi_theta).
    """

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    params: tuple[sp.Symbol, ...]
    xi: tuple[sp.Symbol, ...]

    @property
    def r(self):
        """The shape (gamma1, d1, gamma2, d2, delta1, delta2)."""
        return self.q[3:]

    @property
    def rd(self):
        """The shape rate."""
        return self.qd[3:]

    @property
    def delta(self):
        """The steering angles (delta1, delta2)."""
        return self.q[7:]


@cache
def symbols() -> SteerSymbols:
    """The base model's symbols extended by the steering angles and Ib.

    Returns
    -------
    SteerSymbols
        The base symbols come first, so an expression of the base model is an expression
        of this one.
    """
    base = S.symbols()
    delta = sp.symbols(STEER_SYMBOLS, real=True)
    deltad = sp.symbols(" ".join(n + "dot" for n in STEER_SYMBOLS.split()), real=True)
    Ib = sp.Symbol("Ib", nonnegative=True)
    return SteerSymbols(base.q + delta, base.qd + deltad, base.params + (Ib,), base.xi)


@cache
def geometry() -> dict[str, object]:
    """World-frame points and directions as functions of q (the base model's, plus the
    steered axles ``axles`` a_i = R(delta_i) w_i and rolling directions J a_i)."""
    s = symbols()
    geo = dict(S.geometry())
    w = geo["axles"]
    a = tuple(S.rot(dl) * wi for dl, wi in zip(s.delta, w, strict=True))
    geo["leg_axles"] = w
    geo["axles"] = a
    geo["rolling"] = tuple(S.J * ai for ai in a)
    return geo


def _velocity(point: sp.Matrix) -> sp.Matrix:
    s = symbols()
    return point.jacobian(sp.Matrix(s.q)) * sp.Matrix(s.qd)


@cache
def lagrangian() -> sp.Expr:
    """L = the base model's kinetic energy plus each blade's spin about the vertical."""
    s = symbols()
    Ib = s.params[5]
    thd, g1d, g2d = s.qd[2], s.qd[3], s.qd[5]
    e1d, e2d = s.qd[7], s.qd[8]
    spin = Ib * ((thd + g1d + e1d) ** 2 + (thd + g2d + e2d) ** 2) / 2
    return sp.expand(S.lagrangian() + spin)


@cache
def mass_matrix() -> sp.Matrix:
    """World-frame mass matrix M(q) with L = 1/2 qdot^T M(q) qdot (9 x 9)."""
    s = symbols()
    H = sp.hessian(lagrangian(), sp.Matrix(s.qd))
    return H.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))


@cache
def constraint_forms() -> sp.Matrix:
    """Rows omega_i(q) (2 x 9) with v_Bi . a_i = omega_i(q) qdot: the steered blades'
    no-slip one-forms."""
    s = symbols()
    geo = geometry()
    rows = []
    for Bi, ai in zip(geo["blades"], geo["axles"], strict=True):
        expr = sp.expand(_velocity(Bi).dot(ai))
        rows.append([sp.trigsimp(expr.coeff(qdk)) for qdk in s.qd])
    return sp.Matrix(rows)


def _at_body(expr):
    s = symbols()
    return expr.subs({s.q[0]: 0, s.q[1]: 0, s.q[2]: 0})


@cache
def body_mass_matrix() -> sp.Matrix:
    """Mass matrix in the coordinates (xi, rdot) (9 x 9): the world one at theta = 0."""
    return _at_body(mass_matrix()).applyfunc(sp.simplify)


@cache
def body_constraints() -> sp.Matrix:
    """The constraint rows in (xi, rdot) coordinates (2 x 9), functions of r only."""
    return _at_body(constraint_forms()).applyfunc(sp.simplify)


@cache
def fibre_basis(mode: str) -> sp.Matrix:
    """A basis of S_q as body twists (3 x k), built as the base model's
    (:func:`rollerblader.model.symbolic.fibre_basis`):

    * ``both``: the cross product of the two constraint rows' group parts (a rotation
      about the intersection of the steered axle lines, scaled to stay finite when they
      are parallel); it vanishes where the two axle lines coincide;
    * ``left``/``right``: the rolling direction J a_i in the body frame, oriented as the
      base model's (forwards at gamma = delta = 0), and the unit rotation about B_i;
    * ``none``: the body axes.
    """
    if mode == "none":
        return sp.eye(3)
    A = body_constraints()[:, :3]
    if mode == "both":
        z = A[0, :].T.cross(A[1, :].T)
        return sp.Matrix([sp.simplify(sp.expand_trig(sp.trigsimp(e))) for e in z])
    blade = 0 if mode == "left" else 1
    geo = geometry()
    orient = -1 if blade == 0 else 1  # J w1 points backwards at gamma1 = 0, J w2 forwards
    roll2 = _at_body(orient * geo["rolling"][blade])
    B = _at_body(geo["blades"][blade])
    roll = sp.Matrix([roll2[0], roll2[1], 0])
    spin = sp.Matrix([B[1], -B[0], 1])  # v_O = -omega J B for a unit rotation about B
    return sp.Matrix.hstack(roll, spin).applyfunc(sp.simplify)


@cache
def mode_equations(mode: str):
    """The reduced equations of ``mode`` with steerable blades.

    Parameters
    ----------
    mode : str
        "both", "left", "right" or "none".

    Returns
    -------
    rollerblader.model.equations.ModeEquations
        As for the fixed blades, with the shape r = (gamma1, d1, gamma2, d2, delta1,
        delta2); ``determinant`` vanishes where the steered axle lines coincide.
    """
    from .equations import reduce_mode

    s = symbols()
    return reduce_mode(mode, body_mass_matrix(), body_constraints(), fibre_basis(mode),
                       s.r, s.rd, s.xi, constraint_forms())
