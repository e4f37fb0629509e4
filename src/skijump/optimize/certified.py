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

__all__ = ["StageOptimum", "RemainderBound", "solve_certified"]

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


@dataclass(frozen=True)
class RemainderBound:
    """B(d) ≥ dᵀ∇²v²(ξ)d for every ξ of a box and every step d that stays in it.

    v² = u1² + u2² with u1 = c1 − α1 A_r − β1 F, u2 = c2 + α2 A_r + β2 F
    (Eq. (3.3)/(3.4) of one stage), A_r = Σ S_m sin(P_m·y + const) (3.5) and
    F(y) a quadratic with constant Hessian H (3.6), in coordinates y with the
    posture affine in y. Then

        dᵀ∇²v²d = 2(∇u1·d)² + 2(∇u2·d)² + 2k_A dᵀ∇²A_r d + 2s dᵀHd,

    k_A = α2u2 − α1u1, s = β2u2 − β1u1, and with ξ = r + τd on the step from
    r (τ ∈ [0, 1]), ∇F(ξ)·d = g_F·d + τ dᵀHd exactly (g_F = ∇F(r)), so

    - |∇u_i·d| ≤ |α_i| Σ_m S_m |P_m·d| + |β_i| (|g_F·d| + dᵀ|H|d) =: e_i(d);
    - |dᵀ∇²A_r d| ≤ Σ_m S_m (P_m·d)²;
    - s dᵀHd ≤ s⁺ dᵀH₊d + s⁻ dᵀ(−H₋)d, H = H₊ + H₋ split by the signs of its
      eigenvalues, |H| = H₊ − H₋, s⁺ = max(s, 0), s⁻ = max(−s, 0) over the box;

    B(d) = 2e1² + 2e2² + 2 max|k_A| Σ_m S_m (P_m·d)² + 2(s⁺ dᵀH₊d − s⁻ dᵀH₋d).
    Each term is convex in d, so g·d + ½B(d) over a polytope peaks at a vertex.
    F's curvature enters only through H's own quadratic form, so a force that
    is flat along a direction (a fit from samples along one path) costs
    nothing along it; the large rank-one part 2β²(g_F·d)² is exact; and k_A,
    s come from the range of F over each box (:meth:`curvatures`), not over
    the whole stage box, where an extrapolated fit can reach 100 times the
    force at the optimum.

    Attributes: ``drag_factor`` .. ``normal_offset`` α1, β1, c1, α2, β2, c2 of
    the stage; ``phase_matrix`` P (4, 3); ``area_weights`` S (4,) [m²];
    ``force_hessian`` H, ``force_hessian_pos`` H₊ and ``force_hessian_neg``
    −H₋ (PSD) (3, 3) [N per unit y²].
    """

    drag_factor: float
    friction_factor: float
    along_offset: float
    lift_factor: float
    force_factor: float
    normal_offset: float
    phase_matrix: NDArray[np.float64]
    area_weights: NDArray[np.float64]
    force_hessian: NDArray[np.float64]
    force_hessian_pos: NDArray[np.float64]
    force_hessian_neg: NDArray[np.float64]

    @classmethod
    def from_program(cls, program: StageProgram,
                     to_posture: NDArray[np.float64]) -> RemainderBound:
        """B for NP(j) in coordinates y with θ = ``to_posture`` y + const."""
        f = program.force
        force_jacobian = to_posture[1:3]  # θ3, θ4 against y
        hessian = force_jacobian.T @ np.array([[2 * f.a, f.f], [f.f, 2 * f.c]]) \
            @ force_jacobian
        eigenvalues, vectors = np.linalg.eigh(hessian)
        return cls(
            drag_factor=program.drag_factor,
            friction_factor=program.friction_factor,
            along_offset=program.along_offset,
            lift_factor=program.lift_factor,
            force_factor=program.force_factor,
            normal_offset=program.normal_offset,
            phase_matrix=SEGMENT_DIRECTION_MATRIX @ to_posture,
            area_weights=np.abs(program.frontal_area_m2),
            force_hessian=hessian,
            force_hessian_pos=(vectors * np.maximum(eigenvalues, 0.0)) @ vectors.T,
            force_hessian_neg=(vectors * np.maximum(-eigenvalues, 0.0)) @ vectors.T,
        )

    def force_range(self, force_centre: NDArray[np.float64],
                    force_gradient_centre: NDArray[np.float64],
                    half: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]:
        """Bounds on F over boxes c ± h from F(c) (n,) and ∇F(c) (n, 3) [N].

        F(c + d) = F(c) + ∇F(c)·d + ½dᵀHd exactly, and over |d| ≤ h,
        ½dᵀH₊d ≤ ½ hᵀ|H₊|h (likewise H₋).
        """
        linear = np.abs(force_gradient_centre) @ half
        up = 0.5 * half @ np.abs(self.force_hessian_pos) @ half
        down = 0.5 * half @ np.abs(self.force_hessian_neg) @ half
        return force_centre - linear - down, force_centre + linear + up

    def curvatures(self, force_lo: NDArray[np.float64], force_hi: NDArray[np.float64]
                   ) -> NDArray[np.float64]:
        """(max|k_A|, s⁺, s⁻) per box (n, 3) from F's range; A_r within ±ΣS (3.5)."""
        area_max = float(self.area_weights.sum())
        k_area, k_force = [], []
        for area in (-area_max, area_max):  # k_A and s are affine in (A_r, F): corners
            for force in (force_lo, force_hi):
                u1 = self.along_offset - self.drag_factor * area - self.friction_factor * force
                u2 = self.normal_offset + self.lift_factor * area + self.force_factor * force
                k_area.append(self.lift_factor * u2 - self.drag_factor * u1)
                k_force.append(self.force_factor * u2 - self.friction_factor * u1)
        k_area, k_force = np.array(k_area), np.array(k_force)
        return np.stack([np.abs(k_area).max(axis=0), np.maximum(k_force.max(axis=0), 0.0),
                         np.maximum(-k_force.min(axis=0), 0.0)], axis=-1)

    def __call__(self, step: NDArray[np.float64], force_gradient: NDArray[np.float64],
                 curvatures: NDArray[np.float64]) -> NDArray[np.float64]:
        """B(d) [m²/s²] for steps d (..., 3) from points where ∇F = ``force_gradient``
        (..., 3), with (max|k_A|, s⁺, s⁻) = ``curvatures`` (..., 3) of their box."""
        phase_step = step @ self.phase_matrix.T
        area_first = np.abs(phase_step) @ self.area_weights
        area_second = (phase_step * phase_step) @ self.area_weights
        h_pos = np.einsum("...i,ij,...j->...", step, self.force_hessian_pos, step)
        h_neg = np.einsum("...i,ij,...j->...", step, self.force_hessian_neg, step)
        force_first = np.abs(np.einsum("...i,...i->...", step, force_gradient)) + h_pos + h_neg
        e1 = abs(self.drag_factor) * area_first + abs(self.friction_factor) * force_first
        e2 = abs(self.lift_factor) * area_first + abs(self.force_factor) * force_first
        return 2.0 * (e1 * e1 + e2 * e2 + curvatures[..., 0] * area_second
                      + curvatures[..., 1] * h_pos + curvatures[..., 2] * h_neg)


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

    def remainder_bound(self) -> RemainderBound:
        """B of :class:`RemainderBound` in the reduced coordinates y."""
        return RemainderBound.from_program(self.program, self.to_posture)

    def _factors(self, y: NDArray[np.float64]):
        p, f = self.program, self.program.force
        phase = y @ self.phase_matrix.T + self.phase_offset
        area = np.sin(phase) @ self.area_weights
        t3 = y @ self.to_posture[1] + self.posture_offset[1]
        t4 = y @ self.to_posture[2] + self.posture_offset[2]
        force = (f.a * t3 + f.b) * t3 + (f.c * t4 + f.e) * t4 + f.f * t3 * t4 + f.h
        u1 = p.along_offset - p.drag_factor * area - p.friction_factor * force
        u2 = p.normal_offset + p.lift_factor * area + p.force_factor * force
        return phase, t3, t4, u1, u2, force

    def value(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        """v² at reduced points y [m²/s²]."""
        _, _, _, u1, u2, _ = self._factors(y)
        return u1 * u1 + u2 * u2

    def value_and_gradients(self, y: NDArray[np.float64]) -> tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
            NDArray[np.float64]]:
        """v², ∂v²/∂y, F and ∂F/∂y at reduced points y."""
        p, f = self.program, self.program.force
        phase, t3, t4, u1, u2, force = self._factors(y)
        d_area = (np.cos(phase) * self.area_weights) @ self.phase_matrix
        d_force = (2 * f.a * t3 + f.b + f.f * t4)[..., None] * self.to_posture[1] \
            + (2 * f.c * t4 + f.e + f.f * t3)[..., None] * self.to_posture[2]
        k_area = 2.0 * (p.lift_factor * u2 - p.drag_factor * u1)
        k_force = 2.0 * (p.force_factor * u2 - p.friction_factor * u1)
        return (u1 * u1 + u2 * u2, k_area[..., None] * d_area + k_force[..., None] * d_force,
                force, d_force)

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
                    tolerance_mps: float = DEFAULT_TOLERANCE_MPS,
                    box_budget: int = _MAX_BOXES) -> StageOptimum:
    """Global optimum of NP(j) by branch and bound, proved to ``tolerance_mps``.

    Each box Y ∩ slab (a polytope with vertices V) gets the smaller of two
    upper bounds on v², both from Taylor's theorem with the remainder bound
    B of :class:`RemainderBound` (convex in the step):

    - about the centre c: v²(c) + max_V [g_c·(v − c) + ½B(v − c)];
    - about the best vertex p: v²(p) + max(0, max_V [g_p·(v − p) + ½B(v − p)]).

    A convex function of the step peaks over the polytope at one of its
    vertices, so each is a bound over the whole polytope. The second proves
    a vertex optimum (the common case: F pushes to a box end) on a coarse
    box; the first takes over near an optimum inside a face or edge.

    Parameters
    ----------
    program
        NP(j); feasible (see :func:`~skijump.optimize.stage.check_feasible`).
    tolerance_mps
        Optimality to prove [m/s].
    box_budget
        Most open boxes one level may split into; past it the search stops.

    Returns
    -------
    StageOptimum
        The optimum, with the proved gap: ≤ ``tolerance_mps``, or larger
        when the box budget ran out, which is then logged as a warning
        (the posture is the best found and feasible, but not proved).
    """
    reduced = _Reduced(program)
    remainder = reduced.remainder_bound()

    best_q, best_y = -np.inf, program.previous_posture_rad[reduced.free].copy()
    centre = ((reduced.lower + reduced.upper) / 2.0)[None, :]
    half = (reduced.upper - reduced.lower) / 2.0
    if half.max() > 0:  # the whole box is hardly ever proved at once: start one level down
        centre, half = _split(centre, half, _FIRST_PIECES)
    closed_bound, open_bound, evaluated, exhausted = -np.inf, -np.inf, 0, False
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
        tolerance_q = tolerance_mps * np.sqrt(max(best_q, 0.0))  # half of 2v·tol: a margin
        # curvature of each box from F's range over it, about the box centre
        centre_q, centre_g, centre_f, centre_gf = reduced.value_and_gradients(centre)
        curvatures = remainder.curvatures(*remainder.force_range(centre_f, centre_gf, half))
        # bound about the best vertex
        _, top_g, _, top_gf = reduced.value_and_gradients(top_y)
        bound = top_q + np.maximum(_taylor_excess(points - top_y[:, None, :], feasible, top_g,
                                                  top_gf, curvatures, remainder), 0.0)
        # bound about the centre, where the first does not prune
        open_ = np.flatnonzero(bound > best_q + tolerance_q)
        if open_.size:
            bound[open_] = np.minimum(bound[open_], centre_q[open_] + _taylor_excess(
                deltas[open_], feasible[open_], centre_g[open_], centre_gf[open_],
                curvatures[open_], remainder))
        keep = bound > best_q + tolerance_q
        if not np.all(keep):
            closed_bound = max(closed_bound, float(bound[~keep].max()))
        if not np.any(keep):
            open_bound = -np.inf
            break
        open_bound = float(bound[keep].max())
        centre = centre[keep]
        if centre.shape[0] * _PIECES**3 > box_budget:
            exhausted = True
            break
        centre, half = _split(centre, half, _PIECES)
    else:
        exhausted = True
    upper = max(closed_bound, open_bound, best_q)
    theta = np.clip(reduced.posture(best_y), program.lower_rad, program.upper_rad)
    gap = float(np.sqrt(upper) - np.sqrt(best_q))
    if exhausted and gap > tolerance_mps:
        logger.warning("stage %d: NOT PROVED: the certified search stopped at its budget "
                       "(%d boxes) with a gap of %.3g m/s > %.3g m/s; the posture is the best "
                       "found, not a proved optimum", program.stage, evaluated, gap,
                       tolerance_mps)
    return StageOptimum(posture_rad=theta, gap_mps=gap, boxes=evaluated)


def _taylor_excess(steps: NDArray[np.float64], feasible: NDArray[np.bool_],
                   gradient: NDArray[np.float64], force_gradient: NDArray[np.float64],
                   curvatures: NDArray[np.float64],
                   remainder: RemainderBound) -> NDArray[np.float64]:
    """max over a box's feasible vertices of g·d + ½B(d), d = vertex − reference, (n,)."""
    excess = np.einsum("nkd,nd->nk", steps, gradient) \
        + 0.5 * remainder(steps, force_gradient[:, None, :], curvatures[:, None, :])
    return np.where(feasible, excess, -np.inf).max(axis=1)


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
