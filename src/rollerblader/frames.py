"""Body and world frames of the platform (docs/conventions.md, Configuration): planar vectors turned
by the heading theta, written once for the whole package (NumPy, any leading shape).

The body frame has x forward and y to the left; a velocity (v_x, v_y[, omega]) in the body
frame is R(theta) (v_x, v_y) in the world frame, and the angular part is the same in both.
"""

from __future__ import annotations

import numpy as np


def world_from_body(theta, v) -> np.ndarray:
    """World components of body-frame vectors ``v`` (..., 2) or (..., 3) at heading
    ``theta`` [rad]; a third (angular) component is passed through.

    Parameters
    ----------
    theta : float or numpy.ndarray
        Heading [rad] (broadcast against ``v``'s leading shape).
    v : array_like, shape (..., 2) or (..., 3)
        Body-frame vectors (e.g. velocities [m/s], with [rad/s] as the third).
    """
    v = np.asarray(v, dtype=float)
    c, s = np.cos(theta), np.sin(theta)
    out = v.copy()
    out[..., 0] = c * v[..., 0] - s * v[..., 1]
    out[..., 1] = s * v[..., 0] + c * v[..., 1]
    return out


def body_from_world(theta, v) -> np.ndarray:
    """Body components of world-frame vectors ``v`` (..., 2) or (..., 3) at heading
    ``theta`` [rad]; the inverse of :func:`world_from_body`.

    Parameters
    ----------
    theta : float or numpy.ndarray
        Heading [rad] (broadcast against ``v``'s leading shape).
    v : array_like, shape (..., 2) or (..., 3)
        World-frame vectors (e.g. velocities [m/s], with [rad/s] as the third).
    """
    return world_from_body(-np.asarray(theta, dtype=float), v)
