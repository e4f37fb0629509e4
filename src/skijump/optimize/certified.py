"""The ``certified`` solver: the global optimum of NP(j), proved to a tolerance.

Method
------
1. *Eliminate one angle.* The constraint w·(θ − θ^(j−1)) = 0 is linear, so
   the angle k with the largest |w_k| is a function of the other three,
   θ_k = θ_k^(j−1) + a·(y − y^(j−1)) with y the other three angles and
   a = −w_y / w_k (|a| ≤ 1, so the reduced problem is well scaled). Its box
   becomes a slab sl ≤ a·y ≤ sh, and every reduced point meets the
   constraint exactly.
2. *Bound.* A sub-box Y of the reduced box, cut by the slab, is a 3-D
   polytope whose vertices lie among the box's 8 corners and the 24
   crossings of its edges with the slab's planes. M bounds |∂²v²/∂θ_i∂θ_j|
   over every θ a reduced box reaches (:func:`hessian_bound`), and Taylor's
   theorem gives two upper bounds on v² over the polytope: about the box
   centre, and about the polytope's best vertex, where the bound is convex
   in the barycentric weights and so maximal at a vertex
   (:func:`solve_certified`). The second proves an optimum at a vertex (the
   usual case: F pushes angles to the ends of their boxes) on coarse boxes;
   the first takes over near an optimum inside a face or edge.
3. *Branch.* Boxes whose bound is below the best feasible value found plus
   the tolerance are discarded; the rest are split, all together, level by
   level (numpy over the boxes of a level). The best value is the exact v²
   at every box's vertices, all feasible points.
4. *Polish.* The answer's eliminated angle is recomputed from the other three
   and clipped into its box, so the constraint holds to rounding.

The proof is the bound: when no box is left, every discarded box's bound,
and hence the global maximum, is within ``tolerance_mps`` of the returned
speed. The gap is reported per stage. Bounds are exact mathematics evaluated
in double precision; rounding (~1e-13 m/s) is far below the tolerance.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from itertools import product

import numpy as np
from numpy.typing import NDArray

from skijump.optimize.model import SEGMENT_DIRECTION_MATRIX, SEGMENT_DIRECTION_OFFSET
from skijump.optimize.stage import StageProgram

__all__ = ["StageOptimum", "solve_certified", "hessian_bound"]

logger = logging.getLogger(__name__)

#: Proved optimality target per stage [m/s] (the issue's bar: 1e-6).
DEFAULT_TOLERANCE_MPS = 1e-6
_MAX_LEVELS = 60
_MAX_BOXES = 200_000
_FIRST_PIECES = 3  # the whole box is cut into this many along each long axis first,
_PIECES = 2  # and every open box into this many per level (measured: bench/README.md)

# Corner sign patterns of a 3-D box, and its 12 edges as (varying axis, fixed signs).
_CORNERS = np.array(list(product((-1.0, 1.0), repeat=3)))
_EDGE_AXIS = np.repeat(np.arange(3), 4)
_EDGE_ROWS = np.arange(12)
_EDGE_FIXED = np.array([
    [*pair[:axis], 0.0, *pair[axis:]]
    for axis in range(3) for pair in product((-1.0, 1.0), repeat=2)
])


@dataclass(frozen=True)
class StageOptimum:
    """What a solver found for one NP(j).

    ``posture_rad`` θ^j [rad] (4,); ``gap_mps`` proved upper bound minus the
    achieved speed [m/s] (NaN when nothing is proved); ``boxes`` how many
    boxes (certified) or grid points (grid) were evaluated.
    """

    posture_rad: NDArray[np.float64]
    gap_mps: float
    boxes: int


#: |D| and Σ-free parts of the bounds on A_r's derivatives (A_r = Σ S_m sin(D_m·θ + const)).
_ABS_D = np.abs(SEGMENT_DIRECTION_MATRIX)
_ABS_DD = np.einsum("mi,mj->mij", _ABS_D, _ABS_D)


def _force_range(program: StageProgram, lower: NDArray[np.float64],
                 upper: NDArray[np.float64]) -> tuple[float, float]:
    """Exact range of F(θ3, θ4) (3.6) over the rectangle of θ3, θ4 [N].

    A quadratic's extremes on a rectangle lie at a corner, at a stationary
    point of an edge, or at the interior stationary point.
    """
    f = program.force
    lo3, hi3, lo4, hi4 = float(lower[1]), float(upper[1]), float(lower[2]), float(upper[2])

    def clip(x: float, lo: float, hi: float) -> float:
        return min(max(x, lo), hi)

    points = [(t3, t4) for t3 in (lo3, hi3) for t4 in (lo4, hi4)]
    if f.a != 0:
        points += [(clip(-(f.b + f.f * t4) / (2 * f.a), lo3, hi3), t4) for t4 in (lo4, hi4)]
    if f.c != 0:
        points += [(t3, clip(-(f.e + f.f * t3) / (2 * f.c), lo4, hi4)) for t3 in (lo3, hi3)]
    det = 4 * f.a * f.c - f.f**2
    if det != 0:
        points.append((clip((f.f * f.e - 2 * f.c * f.b) / det, lo3, hi3),
                       clip((f.f * f.b - 2 * f.a * f.e) / det, lo4, hi4)))
    values = [(f.a * t3 + f.b) * t3 + (f.c * t4 + f.e) * t4 + f.f * t3 * t4 + f.h
              for t3, t4 in points]
    return min(values), max(values)


def hessian_bound(program: StageProgram, lower: NDArray[np.float64],
                  upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """M with |∂²v²/∂θ_i∂θ_j| ≤ M_ij everywhere in the box [lower, upper] [m²/s² per rad²].

    v² = u1² + u2², so ∇²v² = 2(∇u1∇u1ᵀ + ∇u2∇u2ᵀ) + 2u1∇²u1 + 2u2∇²u2, and each
    factor is bounded over the box: |∂A_r/∂θ_i| ≤ Σ_m S_m |D_mi| and
    |∂²A_r/∂θ_i∂θ_j| ≤ Σ_m S_m |D_mi D_mj| (A_r = Σ S_m sin(D_m·θ + const),
    Eq. (3.5)); F's gradient is linear (extremes at the corners) and its
    Hessian constant; |u| from the ranges of A_r (|A_r| ≤ ΣS) and F.
    """
    s = np.abs(program.frontal_area_m2)
    grad_area = s @ _ABS_D
    hess_area = np.tensordot(s, _ABS_DD, axes=1)
    f = program.force
    corners34 = [(t3, t4) for t3 in (float(lower[1]), float(upper[1]))
                 for t4 in (float(lower[2]), float(upper[2]))]
    grad_force = np.array([
        0.0,
        max(abs(2 * f.a * t3 + f.b + f.f * t4) for t3, t4 in corners34),
        max(abs(2 * f.c * t4 + f.e + f.f * t3) for t3, t4 in corners34),
        0.0,
    ])
    hess_force = np.zeros((4, 4))
    hess_force[1:3, 1:3] = np.abs([[2 * f.a, f.f], [f.f, 2 * f.c]])
    area_max = float(s.sum())
    force_lo, force_hi = _force_range(program, lower, upper)
    corners = [(area, force) for area in (-area_max, area_max) for force in (force_lo, force_hi)]
    u1_max = max(abs(program.along_offset - program.drag_factor * a_
                     - program.friction_factor * f_) for a_, f_ in corners)
    u2_max = max(abs(program.normal_offset + program.lift_factor * a_
                     + program.force_factor * f_) for a_, f_ in corners)
    g1 = program.drag_factor * grad_area + program.friction_factor * grad_force
    g2 = program.lift_factor * grad_area + program.force_factor * grad_force
    h1 = program.drag_factor * hess_area + program.friction_factor * hess_force
    h2 = program.lift_factor * hess_area + program.force_factor * hess_force
    return 2.0 * (np.outer(g1, g1) + np.outer(g2, g2)) + 2.0 * (u1_max * h1 + u2_max * h2)


class _Reduced:
    """NP(j) in the three free angles y, with θ_k eliminated: θ = T y + t0."""

    def __init__(self, program: StageProgram) -> None:
        w = program.momentum_coefficients
        self.program = program
        self.k = int(np.argmax(np.abs(w)))
        self.free = np.array([i for i in range(4) if i != self.k])
        self.a = -w[self.free] / w[self.k]
        theta_prev = program.previous_posture_rad
        self.lower = program.lower_rad[self.free]
        self.upper = program.upper_rad[self.free]
        self.to_posture = np.zeros((4, 3))
        self.to_posture[self.free, np.arange(3)] = 1.0
        self.to_posture[self.k] = self.a
        self.posture_offset = np.zeros(4)
        self.posture_offset[self.k] = theta_prev[self.k] - self.a @ theta_prev[self.free]
        k_offset = self.posture_offset[self.k]
        self.slab = (program.lower_rad[self.k] - k_offset, program.upper_rad[self.k] - k_offset)
        # φ2..φ5 of Eq. (3.5) and θ3, θ4 of Eq. (3.6), affine in y.
        self.phase_matrix = SEGMENT_DIRECTION_MATRIX @ self.to_posture
        self.phase_offset = (SEGMENT_DIRECTION_MATRIX @ self.posture_offset
                             + SEGMENT_DIRECTION_OFFSET)
        self.area_weights = program.frontal_area_m2
        self._planes = np.array(self.slab)
        self._slab_tol = 1e-12 * (abs(self.slab[0]) + abs(self.slab[1]) + 1.0)
        edge_slope = self.a[_EDGE_AXIS]
        self._edge_crosses = edge_slope != 0  # an edge parallel to the slab has no crossing
        self._inverse_edge_slope = np.where(self._edge_crosses, 1.0 / np.where(
            self._edge_crosses, edge_slope, 1.0), 0.0)

    def posture(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return y @ self.to_posture.T + self.posture_offset

    def taylor_curvature(self) -> NDArray[np.float64]:
        """M of :func:`hessian_bound` over every θ a reduced box can reach, in θ."""
        ends = np.stack([self.lower, self.upper]) @ np.diag(self.a)
        lower = self.program.lower_rad.copy()
        upper = self.program.upper_rad.copy()
        lower[self.k] = self.posture_offset[self.k] + ends.min(axis=0).sum()
        upper[self.k] = self.posture_offset[self.k] + ends.max(axis=0).sum()
        return hessian_bound(self.program, lower, upper)

    def _factors(self, y: NDArray[np.float64]):
        p, f = self.program, self.program.force
        phase = y @ self.phase_matrix.T + self.phase_offset
        area = np.sin(phase) @ self.area_weights
        t3 = y @ self.to_posture[1] + self.posture_offset[1]
        t4 = y @ self.to_posture[2] + self.posture_offset[2]
        force = (f.a * t3 + f.b) * t3 + (f.c * t4 + f.e) * t4 + f.f * t3 * t4 + f.h
        u1 = p.along_offset - p.drag_factor * area - p.friction_factor * force
        u2 = p.normal_offset + p.lift_factor * area + p.force_factor * force
        return phase, t3, t4, u1, u2

    def value(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """v² at reduced points y [m²/s²]."""
        _, _, _, u1, u2 = self._factors(y)
        return u1 * u1 + u2 * u2

    def value_and_gradient(self, y: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                                   NDArray[np.float64]]:
        """v² and ∂v²/∂y at reduced points y."""
        p, f = self.program, self.program.force
        phase, t3, t4, u1, u2 = self._factors(y)
        d_area = (np.cos(phase) * self.area_weights) @ self.phase_matrix
        d_force = (2 * f.a * t3 + f.b + f.f * t4)[..., None] * self.to_posture[1] \
            + (2 * f.c * t4 + f.e + f.f * t3)[..., None] * self.to_posture[2]
        k_area = 2.0 * (p.lift_factor * u2 - p.drag_factor * u1)
        k_force = 2.0 * (p.force_factor * u2 - p.friction_factor * u1)
        return u1 * u1 + u2 * u2, k_area[..., None] * d_area + k_force[..., None] * d_force

    def vertices(self, centre: NDArray[np.float64],
                 half: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Candidate vertices δ of (centre ± half) ∩ slab, shape ``(n, 32, 3)``, and which are.

        The polytope's vertices are among the box's 8 corners and the 24
        crossings of its 12 edges with the slab's two planes.
        """
        n = centre.shape[0]
        at_centre = centre @ self.a
        corners = _CORNERS * half
        edges_fixed = _EDGE_FIXED * half
        limit = half[_EDGE_AXIS]
        # the step along each edge's axis to each plane, shape (n, 2, 12)
        step = (self._planes[None, :, None] - at_centre[:, None, None]
                - (edges_fixed @ self.a)[None, None, :]) * self._inverse_edge_slope
        on_edge = self._edge_crosses & (np.abs(step) <= limit * (1 + 1e-12))
        deltas = np.empty((n, 32, 3))
        deltas[:, :8] = corners
        crossings = deltas[:, 8:].reshape(n, 2, 12, 3)
        crossings[:] = edges_fixed
        crossings[:, :, _EDGE_ROWS, _EDGE_AXIS] = np.minimum(np.maximum(step, -limit), limit)
        corner_slab = at_centre[:, None] + corners @ self.a
        feasible = np.empty((n, 32), dtype=bool)
        feasible[:, :8] = (corner_slab >= self._planes[0] - self._slab_tol) & (
            corner_slab <= self._planes[1] + self._slab_tol)
        feasible[:, 8:] = on_edge.reshape(n, 24)
        return deltas, feasible


def solve_certified(program: StageProgram, *,
                    tolerance_mps: float = DEFAULT_TOLERANCE_MPS) -> StageOptimum:
    """Global optimum of NP(j) by branch and bound, proved to ``tolerance_mps``.

    Each box Y ∩ slab (a polytope with vertices V) gets the smaller of two
    upper bounds on v², both from Taylor's theorem with the Hessian bound M:

    - about the centre c: v²(c) + max_V g_c·(v − c) + ½ ζᵀMζ, ζ = |J| h;
    - about the best vertex p: every y in the polytope is p + Σλ_i(v_i − p)
      with λ ≥ 0, Σλ ≤ 1, and g_p·(y − p) + ½ Σ_k R_k ζ_k² (R = row sums of
      M, ζ = |J||y − p|) is convex in λ, so its maximum over the polytope is
      at a vertex: v²(p) + max(0, max_i g_p·(v_i − p) + ½ Σ_k R_k ζ_ik²).

    The second proves a vertex optimum (the common case: F pushes to a box
    end) on a coarse box, where the first would need small boxes.

    Parameters
    ----------
    program
        NP(j); feasible (see :func:`~skijump.optimize.stage.check_feasible`).
    tolerance_mps
        Optimality to prove [m/s].

    Returns
    -------
    StageOptimum
        The optimum, with the proved gap (≤ ``tolerance_mps`` unless the box
        budget ran out, which is logged).
    """
    reduced = _Reduced(program)
    curvature = reduced.taylor_curvature()
    row_sums = curvature.sum(axis=1)
    jac_abs = np.abs(reduced.to_posture)

    best_q, best_y = -np.inf, program.previous_posture_rad[reduced.free].copy()
    centre = ((reduced.lower + reduced.upper) / 2.0)[None, :]
    half = (reduced.upper - reduced.lower) / 2.0
    if half.max() > 0:  # the whole box is hardly ever proved at once: start one level down
        centre, half = _split(centre, half, _FIRST_PIECES)
    closed_bound, open_bound, evaluated = -np.inf, -np.inf, 0
    for _level in range(_MAX_LEVELS):
        deltas, feasible = reduced.vertices(centre, half)
        rows = np.flatnonzero(feasible.any(axis=1))
        if rows.size == 0:
            open_bound = -np.inf
            break
        centre, deltas, feasible = centre[rows], deltas[rows], feasible[rows]
        n, evaluated = centre.shape[0], evaluated + centre.shape[0]
        points = centre[:, None, :] + deltas
        vertex_q = np.full(feasible.shape, -np.inf)
        vertex_q[feasible] = reduced.value(points[feasible])
        top = np.argmax(vertex_q, axis=1)
        index = np.arange(n)
        top_q, top_y = vertex_q[index, top], points[index, top]
        i = int(np.argmax(top_q))
        if top_q[i] > best_q:
            best_q, best_y = float(top_q[i]), top_y[i].copy()
        # bound about the best vertex
        _, top_g = reduced.value_and_gradient(top_y)
        offsets = points - top_y[:, None, :]
        box_of = np.nonzero(feasible)[0]
        live = offsets[feasible]
        spread = np.abs(live) @ jac_abs.T
        excess = np.full(feasible.shape, -np.inf)
        excess[feasible] = np.einsum("kd,kd->k", live, top_g[box_of]) \
            + 0.5 * (spread * spread) @ row_sums
        bound = top_q + np.maximum(excess.max(axis=1), 0.0)
        tolerance_q = tolerance_mps * np.sqrt(max(best_q, 0.0))  # half of 2v·tol: a margin
        # bound about the centre, where the first does not prune
        open_ = np.flatnonzero(bound > best_q + tolerance_q)
        if open_.size:
            centre_q, centre_g = reduced.value_and_gradient(centre[open_])
            linear = np.einsum("nkd,nd->nk", deltas[open_], centre_g)
            linear = np.where(feasible[open_], linear, -np.inf).max(axis=1)
            zeta = jac_abs @ half
            bound[open_] = np.minimum(bound[open_], centre_q + linear
                                      + 0.5 * zeta @ curvature @ zeta)
        tolerance_q = tolerance_mps * np.sqrt(max(best_q, 0.0))  # half of 2v·tol: a margin
        keep = bound > best_q + tolerance_q
        if not np.all(keep):
            closed_bound = max(closed_bound, float(bound[~keep].max()))
        if not np.any(keep):
            open_bound = -np.inf
            break
        open_bound = float(bound[keep].max())
        centre = centre[keep]
        if centre.shape[0] * _PIECES**3 > _MAX_BOXES:
            logger.warning("stage %d: box budget reached; the gap is reported as found",
                           program.stage)
            break
        centre, half = _split(centre, half, _PIECES)
    upper = max(closed_bound, open_bound, best_q)
    theta = np.clip(reduced.posture(best_y), program.lower_rad, program.upper_rad)
    gap = float(np.sqrt(upper) - np.sqrt(best_q))
    return StageOptimum(posture_rad=theta, gap_mps=gap, boxes=evaluated)


def _split(centre: NDArray[np.float64], half: NDArray[np.float64],
           pieces: int = 2) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Cut every box into ``pieces`` along each long axis (those over half the longest)."""
    long = half > 0.5 * half.max()
    new_half = np.where(long, half / pieces, half)
    offsets = _split_offsets(int(long @ [1, 2, 4]), pieces) * new_half
    children = centre[:, None, :] + offsets[None, :, :]
    return children.reshape(-1, 3), new_half


@functools.cache
def _split_offsets(mask: int, pieces: int) -> NDArray[np.float64]:
    """Child centres in units of the child half-width, for the axes set in ``mask``."""
    steps = np.arange(pieces) * 2.0 - (pieces - 1)
    axes = [steps if mask >> a & 1 else np.zeros(1) for a in range(3)]
    return np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=-1)
