"""Lift/drag ratio K per stage: the session's list, or the wind-tunnel table by posture.

K_j enters (3.4) with the posture of stage j. From a wind-tunnel table, K_j
is interpolated at the motion law's posture at the end of stage j, θ(t_j)
of Eq. (3.12) (:func:`skijump.core.model.posture_at`; MODEL.md: the law runs
from θ⁰ at t = 0 to θ^T at t = T).

Interpolation scheme: only the posture angles that vary in the table are
used as coordinates (a wind tunnel usually varies two or three). With one,
linear interpolation, held constant beyond the ends; with more, linear
interpolation on the Delaunay triangulation of the table's postures, and
the nearest measured posture outside their hull or when the postures do not
span their space.
"""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import LinearNDInterpolator, NearestNDInterpolator
from scipy.spatial import QhullError

from skijump.core.records import LiftDragTable

__all__ = ["interpolate_lift_drag"]

logger = logging.getLogger(__name__)


def interpolate_lift_drag(table: LiftDragTable, posture_rad: ArrayLike) -> NDArray[np.float64]:
    """K at each posture, from the wind-tunnel table (scheme in the module notes).

    Parameters
    ----------
    table
        Measured postures [rad], shape ``(k, 4)``, and K [-], shape ``(k,)``.
    posture_rad
        Postures [rad], shape ``(n, 4)``.

    Returns
    -------
    numpy.ndarray
        K [-], shape ``(n,)``.
    """
    points = np.asarray(table.posture_rad, dtype=np.float64)
    k_values = np.asarray(table.lift_drag_ratio, dtype=np.float64)
    query = np.asarray(posture_rad, dtype=np.float64)
    varying = np.ptp(points, axis=0) > 1e-9
    if points.shape[0] == 1 or not varying.any():
        return np.full(query.shape[0], float(np.mean(k_values)))
    x, q = points[:, varying], query[:, varying]
    if x.shape[1] == 1:
        order = np.argsort(x[:, 0])
        return np.interp(q[:, 0], x[order, 0], k_values[order])
    nearest = NearestNDInterpolator(x, k_values)
    try:
        linear = LinearNDInterpolator(x, k_values)
    except QhullError:
        logger.info("wind-tunnel postures do not span their space: nearest posture used")
        return nearest(q)
    value = linear(q)
    outside = np.isnan(value)
    if outside.any():
        logger.info("%d stage posture(s) outside the wind-tunnel postures: nearest used",
                    int(outside.sum()))
        value[outside] = nearest(q[outside])
    return value
