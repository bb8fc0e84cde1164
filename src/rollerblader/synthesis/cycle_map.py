"""The cycle map of a gait: the state at a cycle boundary to the state one cycle later.

A gait is periodic in its shape, so what changes from one cycle boundary to the next is
the pose (which the dynamics do not depend on: they are invariant under rigid motions of
the plane) and the body velocity xi = (xi_x, xi_y, xi_theta). The pose-free state at a
boundary is therefore the body velocity, restricted to what the blades down at t = 0
allow with the gait's shape rate there: with both blades down one direction is left (the
momentum along the blades' rolling), with one blade down two, with none three. Its
coordinates ``z`` are taken along an orthonormal basis ``N`` of the directions the blades
allow, ``xi = xi_p + N z`` (``xi_p`` the least-norm velocity the shape rate forces).

The cycle map ``P`` takes ``z`` at t = 0 to ``z`` at t = T. A periodic orbit is a fixed
point ``P(z*) = z*``; its *multipliers* are the eigenvalues of the Jacobian ``dP/dz`` at
``z*``. All of them inside the unit circle: a run that starts near the orbit settles onto
it, its distance shrinking by about the spectral radius every cycle; one outside: the
distance grows by that factor per cycle, and a run must start exactly on the orbit to
stay on it. :func:`cycle_map` computes the Jacobian by central differences of the exact
simulation (two runs per direction, at the simulator tolerance ``rtol``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import ParameterError, finite
from ..gaits import Gait
from ..model.robot import Robot

DEFAULT_STEP = 1e-5   # m/s (rad/s for xi_theta): central-difference step along each direction
DEFAULT_RTOL = 1e-10  # simulator tolerance of the runs


@dataclass(frozen=True, eq=False)
class CycleMap:
    """The cycle map of a gait at one boundary state, linearised.

    Attributes
    ----------
    velocity : numpy.ndarray, shape (3,)
        Body velocity at the cycle's start, t = 0 (xi_x [m/s], xi_y [m/s], xi_theta
        [rad/s], body frame).
    next_velocity : numpy.ndarray, shape (3,)
        Body velocity one cycle later, t = T (same units).
    basis : numpy.ndarray, shape (3, k)
        Orthonormal directions of body velocity the blades down at t = 0 allow (k = 1
        with both blades down, 2 with one, 3 with none) [dimensionless].
    jacobian : numpy.ndarray, shape (k, k)
        d z(T) / d z(0), z the coordinates of the velocity along ``basis``
        [dimensionless: (m/s) per (m/s), rad/s per rad/s, and their ratios].
    multipliers : numpy.ndarray, shape (k,)
        Eigenvalues of ``jacobian`` (complex), largest modulus first.
    displacement : numpy.ndarray, shape (3,)
        The motion over the cycle from ``velocity`` (x [m], y [m] in the body frame at
        the start, theta [rad]).
    simulations : int
        Exact simulations run for it.
    """

    velocity: np.ndarray
    next_velocity: np.ndarray
    basis: np.ndarray
    jacobian: np.ndarray
    multipliers: np.ndarray
    displacement: np.ndarray
    simulations: int

    @property
    def spectral_radius(self) -> float:
        """Largest modulus of the multipliers [dimensionless]."""
        return float(np.abs(self.multipliers).max()) if self.multipliers.size else 0.0

    @property
    def stability_margin(self) -> float:
        """``1 - spectral_radius``: positive when the orbit attracts [dimensionless]."""
        return 1.0 - self.spectral_radius

    @property
    def attracting(self) -> bool:
        """Whether every multiplier lies inside the unit circle."""
        return self.spectral_radius < 1.0

    @property
    def periodicity(self) -> float:
        """Size of the change of body velocity over the cycle, |xi(T) - xi(0)| [m/s or
        rad/s mixed; 0 at a periodic orbit]."""
        return float(np.linalg.norm(self.next_velocity - self.velocity))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready form: multipliers as [real, imaginary] pairs."""
        return {"velocity": [float(v) for v in self.velocity],
                "next_velocity": [float(v) for v in self.next_velocity],
                "multipliers": multiplier_pairs(self.multipliers),
                "spectral_radius": self.spectral_radius,
                "stability_margin": self.stability_margin,
                "attracting": self.attracting}


def multiplier_pairs(multipliers: np.ndarray) -> list[list[float]]:
    """Multipliers as ``[real, imaginary]`` pairs (JSON has no complex numbers).

    Parameters
    ----------
    multipliers : numpy.ndarray
        Complex eigenvalues [dimensionless].
    """
    return [[float(np.real(m)), float(np.imag(m))] for m in np.asarray(multipliers)]


def admissible(robot: Robot, gait: Gait, velocity: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """The body velocity the blades down at t = 0 accept nearest ``velocity``, and the
    directions they leave free.

    Parameters
    ----------
    robot : Robot
        The robot.
    gait : Gait
        The gait (its shape, shape rate and contacts at t = 0).
    velocity : numpy.ndarray, optional
        A body velocity (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]) (default zero).

    Returns
    -------
    xi : numpy.ndarray, shape (3,)
        ``velocity`` less its component the blades forbid (least squares).
    basis : numpy.ndarray, shape (3, k)
        Orthonormal basis of the free directions.
    """
    from ..model.kernels import body_terms

    xi = np.zeros(3) if velocity is None else np.asarray(velocity, dtype=float).reshape(3)
    sample = gait.shape(0.0)
    rows = [b for b, down in enumerate(gait.contacts(0.0)) if down]
    if not rows:
        return xi.copy(), np.eye(3)
    Mb, Ab = np.empty((7, 7)), np.empty((2, 7))
    body_terms(sample.r, robot.params, Mb, Ab)
    A = Ab[rows]
    xi = xi - np.linalg.pinv(A[:, :3]) @ (A @ np.concatenate([xi, sample.rdot]))
    _, sv, vt = np.linalg.svd(A[:, :3])
    rank = int((sv > 1e-12 * max(1.0, sv.max())).sum())
    return xi, vt[rank:].T.copy()


def cycle_map(robot: Robot, gait: Gait, velocity: np.ndarray | None = None, *,
              step: float = DEFAULT_STEP, rtol: float = DEFAULT_RTOL) -> CycleMap:
    """The cycle map of ``gait`` at the boundary state ``velocity``, with its Jacobian and
    multipliers (see the module's notes).

    Parameters
    ----------
    robot : Robot
        The robot (ideal blades).
    gait : Gait
        The gait.
    velocity : numpy.ndarray, optional
        Body velocity at t = 0 (xi_x [m/s], xi_y [m/s], xi_theta [rad/s]); projected onto
        what the blades down at t = 0 accept. Default: the state a run from rest starts
        in (zero momentum).
    step : float, optional
        Central-difference step along each free direction [m/s or rad/s], 1e-9..1e-2.
    rtol : float, optional
        Relative tolerance of the simulations, 1e-13..1e-6.

    Returns
    -------
    CycleMap
    """
    from ..simulation.batch import simulate_many

    if not isinstance(robot, Robot):
        raise ParameterError("robot", robot, "a rollerblader.Robot")
    if not isinstance(gait, Gait):
        raise ParameterError("gait", gait, "a rollerblader.Gait")
    step = finite("step", step, low=1e-9, high=1e-2)
    rtol = finite("rtol", rtol, low=1e-13, high=1e-6)
    kw = dict(cycles=1, rate=8.0 / gait.period, rtol=rtol, atol=rtol * 1e-2, workers=1)
    extra = int(velocity is None)
    if velocity is None:
        start = simulate_many(robot, [gait], **kw)[0]
        if not start.success:
            raise ParameterError("gait", gait.name, f"a gait that simulates ({start.message})")
        velocity = start.cycle_xi[0]
    xi0, basis = admissible(robot, gait, velocity)
    k = basis.shape[1]
    starts = [xi0] + [xi0 + s * step * basis[:, j] for j in range(k) for s in (1.0, -1.0)]
    runs = [simulate_many(robot, [gait], initial_velocity=v, **kw)[0] for v in starts]
    for run in runs:
        if not run.success:
            raise ParameterError("velocity", tuple(float(v) for v in xi0),
                                 f"a start the gait simulates from ({run.message})")
    ends = [run.cycle_xi[-1] for run in runs]
    J = np.empty((k, k))
    for j in range(k):
        J[:, j] = basis.T @ (ends[1 + 2 * j] - ends[2 + 2 * j]) / (2.0 * step)
    mult = np.linalg.eigvals(J) if k else np.zeros(0, dtype=complex)
    mult = mult[np.argsort(-np.abs(mult), kind="stable")]
    return CycleMap(velocity=xi0, next_velocity=ends[0], basis=basis, jacobian=J,
                    multipliers=mult, displacement=runs[0].cycle_displacements()[0],
                    simulations=len(runs) + extra)


__all__ = ["CycleMap", "admissible", "cycle_map", "multiplier_pairs"]
