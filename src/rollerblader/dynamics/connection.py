"""The reduced equations as objects a researcher can evaluate at any shape.

For a contact mode, :class:`ReducedDynamics` gives, at a shape r = (gamma1, d1, gamma2, d2):

* ``basis(r)``: the model's basis Z(r) of the constrained fibre distribution S_q (body
  twists, 3 x k);
* ``momenta(r, xi, rdot)``: the generalised momenta p = Z^T dl/dxi (paper Eq. 10);
* ``connection(r)``: (A, Iinv) with xi = -A(r) rdot + Iinv(r) p (paper Eq. 13);
* ``momentum_rate(r, rdot, p)``: dp/dt (paper Eq. 11), and
  ``momentum_coefficients(r)``: the sigmas of the paper's Eq. 14,
  dp_j/dt = 1/2 rdot^T s_rr[j] rdot + p^T s_pr[j] rdot + p^T s_pp[j] p;
* ``reconstruct(theta, xi)``: the group velocity (paper's reconstruction).

Everything is computed from the generated kernels (no SymPy); the symbolic formulas are
printed by :mod:`rollerblader.model.equations`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import ParameterError, RollerbladerError
from ..model.kernels import body_terms
from ..model.robot import Robot
from ..modes import MODE_BLADES
from .common import MODE_NAMES, raw_basis
from .reduced import momentum_rate as _momentum_rate
from .transitions import world_velocity


@dataclass(frozen=True)
class ReducedDynamics:
    """The reduced equations of one contact mode.

    Parameters
    ----------
    robot : Robot
        Physical parameters.
    mode : {"both", "left", "right", "none"}
        Which blades are down ("left" = blade 1 only).
    """

    robot: Robot
    mode: str

    def __post_init__(self):
        if self.mode not in MODE_NAMES:
            raise ParameterError("mode", self.mode, f"one of {list(MODE_NAMES)}")

    @property
    def index(self) -> int:
        return MODE_NAMES.index(self.mode)

    @property
    def dim(self) -> int:
        """Dimension k of S_q (number of generalised momenta)."""
        return 3 - len(MODE_BLADES[self.mode])

    def _terms(self, r):
        r = np.asarray(r, dtype=float).reshape(4)
        Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
        body_terms(r, self.robot.params, Mb, Ab)
        Z, dZ = np.empty((3, 3)), np.empty((3, 3, 4))
        k = raw_basis(self.index, r, self.robot.params, Z, dZ)
        return r, Mb, Ab, Z[:, :k], dZ[:, :k, :]

    def mass_matrix(self, r) -> np.ndarray:
        """Body-frame mass matrix of l(r, xi, rdot) = 1/2 [xi; rdot]^T M [xi; rdot].

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        """
        return self._terms(r)[1]

    def constraints(self, r) -> np.ndarray:
        """Rows (one per blade down) of the constraints in (xi, rdot): (n_down, 7).

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        """
        _, _, Ab, _, _ = self._terms(r)
        return Ab[list(MODE_BLADES[self.mode])]

    def basis(self, r) -> np.ndarray:
        """Z(r), a basis of S_q as body twists (3, k).

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        """
        return self._terms(r)[3].copy()

    def momenta(self, r, xi, rdot) -> np.ndarray:
        """p = Z^T (M_xx xi + M_xr rdot) (k,).

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        xi : array_like, shape (3,)
            Body velocity (xi_x, xi_y, xi_theta) [m/s, m/s, rad/s].
        rdot : array_like, shape (4,)
            Shape rate [rad/s, m/s, rad/s, m/s].
        """
        _, Mb, _, Z, _ = self._terms(r)
        return Z.T @ (Mb[:3, :3] @ np.asarray(xi, float) + Mb[:3, 3:] @ np.asarray(rdot, float))

    def connection(self, r) -> tuple[np.ndarray, np.ndarray]:
        """(A (3, 4), Iinv (3, k)) with xi = -A rdot + Iinv p.

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].

        Raises
        ------
        RollerbladerError
            At a singular configuration (two blades down, axle lines coincident).
        """
        r, Mb, Ab, Z, _ = self._terms(r)
        rows = [Ab[i, :3] for i in MODE_BLADES[self.mode]]
        rhs_r = [Ab[i, 3:] for i in MODE_BLADES[self.mode]]
        S = np.vstack(rows + [Z.T @ Mb[:3, :3]])
        Rr = np.vstack(rhs_r + [Z.T @ Mb[:3, 3:]])
        Rp = np.vstack([np.zeros((len(rows), self.dim)), np.eye(self.dim)])
        if np.linalg.cond(S) > 1e12:
            raise RollerbladerError(
                f"connection of mode {self.mode} is singular at r = "
                f"({', '.join(f'{v:.6g}' for v in r)}): both axle "
                "lines coincide (gamma1 = gamma2 = 0); the velocity there is a limit along "
                "the path, which simulate() evaluates")
        return np.linalg.solve(S, Rr), np.linalg.solve(S, Rp)

    def body_velocity(self, r, rdot, p) -> np.ndarray:
        """xi = -A(r) rdot + Iinv(r) p (3,).

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        rdot : array_like, shape (4,)
            Shape rate [rad/s, m/s, rad/s, m/s].
        p : array_like, shape (k,)
            Generalised momenta along the basis of S_q.
        """
        A, B = self.connection(r)
        return -A @ np.asarray(rdot, float) + B @ np.asarray(p, float)

    def momentum_rate(self, r, rdot, p) -> np.ndarray:
        """dp/dt at shape r, shape rate rdot and momenta p (k,) (paper Eq. 11).

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        rdot : array_like, shape (4,)
            Shape rate [rad/s, m/s, rad/s, m/s].
        p : array_like, shape (k,)
            Generalised momenta along the basis of S_q.
        """
        r, Mb, _, Z, dZ = self._terms(r)
        rdot = np.asarray(rdot, float)
        xi = self.body_velocity(r, rdot, p)
        Zt = np.zeros((3, 3))
        Ztd = np.zeros((3, 3))
        Zt[:, :self.dim] = Z
        Ztd[:, :self.dim] = np.einsum("ijk,k->ij", dZ, rdot)
        out = np.zeros(3)
        _momentum_rate(self.dim, xi, rdot, Mb, Zt, Ztd, out)
        return out[:self.dim]

    def momentum_coefficients(self, r) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The paper's Eq. 14: (s_rr (k, 4, 4), s_pr (k, k, 4), s_pp (k, k, k)), symmetric
        in the quadratic slots, with dp_j/dt = 1/2 rdot^T s_rr[j] rdot + p^T s_pr[j] rdot
        + p^T s_pp[j] p. Extracted exactly from the quadratic form by polarisation.

        Parameters
        ----------
        r : array_like, shape (4,)
            Shape (gamma1, d1, gamma2, d2) [rad, m, rad, m].
        """
        k = self.dim
        n = 4 + k
        E = np.eye(n)

        def f(v):
            return self.momentum_rate(r, v[:4], v[4:])

        H = np.zeros((k, n, n))  # dp/dt = 1/2 v^T H v
        diag = [f(E[i]) for i in range(n)]
        for i in range(n):
            H[:, i, i] = 2 * diag[i]
            for j in range(i + 1, n):
                val = f(E[i] + E[j]) - diag[i] - diag[j]
                H[:, i, j] = H[:, j, i] = val
        s_rr = H[:, :4, :4]
        s_pr = H[:, 4:, :4]
        s_pp = 0.5 * H[:, 4:, 4:]
        return s_rr, s_pr, s_pp

    @staticmethod
    def reconstruct(theta: float, xi) -> np.ndarray:
        """Group velocity (xdot, ydot, thetadot) = (R(theta) xi_xy, xi_theta).

        Parameters
        ----------
        theta : float
            Heading [rad].
        xi : array_like, shape (3,)
            Body velocity (xi_x, xi_y, xi_theta) [m/s, m/s, rad/s].
        """
        return world_velocity(theta, xi)
