"""The ``certified`` solver: the global optimum of NP(j), proved to a tolerance.

Method
------
1. *Eliminate one angle.* The constraint w·(θ − θ^(j−1)) = 0 is linear, so
   one angle θ_k is a function of the other three,
   θ_k = θ_k^(j−1) + a·(y − y^(j−1)) with y the other three angles and
   a = −w_y / w_k. Its box becomes a slab sl ≤ a·y ≤ sh, and every reduced
   point meets the constraint exactly. k is the angle whose box the
   constraint sweeps most, |w_k|·range_k, among those with |w_k| at least a
   quarter of the largest (|a| ≤ 4, well scaled): the slab is then wide
   against the reduced box (eliminating a narrow-boxed angle leaves a thin
   slab that most sub-boxes miss or stick out of: 10 times the boxes on a
   fitted session).
2. *Bound.* A sub-box Y of the reduced box, cut by the slab, is a 3-D
   polytope whose vertices lie among the box's 8 corners and the 24
   crossings of its edges with the slab's planes. Taylor's theorem with the
   remainder bound B of :class:`RemainderBound`, convex in the step, gives
   two upper bounds on v² over the polytope, each the largest of a convex
   function over its vertices: about the box centre, and about the
   polytope's best vertex (:func:`solve_certified`). The second proves an
   optimum at a vertex (the usual case: F pushes angles to the ends of their
   boxes) on coarse boxes, often the whole stage box at once; the first takes
   over near an optimum inside a face or edge.
3. *Branch.* Boxes whose bound is below the best feasible value found plus
   the tolerance are discarded; the rest are split, all together, level by
   level (numpy over the boxes of a level). The best value is the exact v²
   at every box's vertices, all feasible points.
4. *Polish.* When a level leaves boxes open for the first time, and again at
   the end when the bound is above the best vertex found (an optimum inside
   a face or edge, found to the tolerance), SLSQP climbs from the best
   vertex in the reduced coordinates, where box and slab are linear; the
   better point is kept (early, it prunes more: a quarter to a third fewer
   boxes on the fitted sample sessions). The answer's eliminated angle is
   recomputed from the other three and clipped into its box, so the
   constraint holds to rounding.

The proof is the bound: when no box is left, every discarded box's bound,
and hence the global maximum, is within ``tolerance_mps`` of the returned
speed. The gap is reported per stage; a stage whose search runs out of its
box budget first keeps the gap it reached and is logged as not proved.
Bounds are exact mathematics evaluated in double precision; rounding
(~1e-13 m/s) is far below the tolerance.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from itertools import product

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import minimize

from skijump.optimize.model import SEGMENT_DIRECTION_MATRIX, SEGMENT_DIRECTION_OFFSET
from skijump.optimize.stage import StageProgram

__all__ = ["StageOptimum", "RemainderBound", "solve_certified"]

logger = logging.getLogger(__name__)

#: Proved optimality target per stage [m/s] (the issue's bar: 1e-6).
DEFAULT_TOLERANCE_MPS = 1e-6
_MAX_LEVELS = 60
_MAX_BOXES = 200_000  # open boxes one level may split into
_PIECES = 2  # every open box is cut into this many along each long axis per level

# Corner sign patterns of a 3-D box, and its 12 edges as (varying axis, fixed signs).
_CORNERS = np.array(list(product((-1.0, 1.0), repeat=3)))
_EDGE_AXIS = np.repeat(np.arange(3), 4)
_EDGE_ROWS = np.arange(12)
_EDGE_FIXED = np.array([
    [*pair[:axis], 0.0, *pair[axis:]]
    for axis in range(3) for pair in product((-1.0, 1.0), repeat=2)
])
_VERTICES = 32  # 8 corners + 12 edges × 2 planes
_ONES = np.ones(3)
# The angles kept when θ_k is eliminated, and y → θ for them (row k filled in per stage).
_FREE = tuple(np.array([i for i in range(4) if i != k]) for k in range(4))
_SELECT = tuple(np.eye(4)[:, free] for free in _FREE)


def _dot(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise a·b over a last axis of 3 (a matmul: sum and einsum are slow on it)."""
    return (a * b) @ _ONES


@functools.lru_cache(maxsize=64)
def _force_hessian(a: float, c: float, f: float) -> NDArray[np.float64]:
    """∇²F of Eq. (3.6) in (θ3, θ4) [N/rad²]: [[2a, f], [f, 2c]] (read only)."""
    hessian = np.array([[2 * a, f], [f, 2 * c]])
    hessian.setflags(write=False)
    return hessian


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


def split_definite(matrix: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                         NDArray[np.float64]]:
    """(P, N), both positive semidefinite, with P − N = ``matrix`` (symmetric 2×2).

    By the eigenvalues λ₊ ≥ λ₋ of [[p, r], [r, q]]: λ = (p+q)/2 ± √(((p−q)/2)² + r²);
    P = λ₊⁺ E₊ and N = λ₋⁻ E₋ with the spectral projectors
    E₊ = (M − λ₋I)/(λ₊ − λ₋), E₋ = I − E₊ (x⁺ = max(x, 0), x⁻ = max(−x, 0)).
    """
    p, r, q = float(matrix[0, 0]), float(matrix[0, 1]), float(matrix[1, 1])
    mean, radius = 0.5 * (p + q), float(np.hypot(0.5 * (p - q), r))
    high, low = mean + radius, mean - radius
    if low >= 0:
        return matrix.copy(), np.zeros((2, 2))
    if high <= 0:
        return np.zeros((2, 2)), -matrix
    projector = (matrix - low * np.eye(2)) / (high - low)
    return high * projector, -low * (np.eye(2) - projector)


@functools.lru_cache(maxsize=64)
def _split_force_hessian(a: float, c: float, f: float) -> tuple[NDArray[np.float64],
                                                                NDArray[np.float64]]:
    """:func:`split_definite` of F's Hessian; one force serves every stage (read only)."""
    parts = split_definite(_force_hessian(a, c, f))
    for part in parts:
        part.setflags(write=False)
    return parts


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

    - |∇u_i·d| ≤ |α_i| Σ_m S_m |P_m·d| + |β_i| (|g_F·d| + dᵀH₊d + dᵀH₋d) =: e_i(d);
    - |dᵀ∇²A_r d| ≤ Σ_m S_m (P_m·d)²;
    - s dᵀHd ≤ s⁺ dᵀH₊d + s⁻ dᵀH₋d, with H = H₊ − H₋ split into two positive
      semidefinite parts (:func:`split_definite`), s⁺ = max(s, 0) and
      s⁻ = max(−s, 0) over the box;

    B(d) = 2e1² + 2e2² + 2 max|k_A| Σ_m S_m (P_m·d)² + 2(s⁺ dᵀH₊d + s⁻ dᵀH₋d).
    Each term is convex in d, so g·d + ½B(d) over a polytope peaks at a vertex.
    F's curvature enters only through H's own quadratic form, so a force that
    is flat along a direction (a fit from samples along one path) costs
    nothing along it; the large rank-one part 2β²(g_F·d)² is exact; and k_A,
    s come from the range of F over each box (:meth:`curvatures`), not over
    the whole stage box, where an extrapolated fit can reach 100 times the
    force at the optimum.

    Attributes: ``program`` the stage, whose ``drag_factor`` .. ``normal_offset``
    are α1, β1, c1, α2, β2, c2 (:class:`~skijump.optimize.stage.StageProgram`);
    ``phase_matrix`` P (4, 3); ``area_weights`` S (4,) [m²]; ``force_hessian_pos``
    H₊ and ``force_hessian_neg`` H₋, (3, 3), positive semidefinite [N per unit y²].
    """

    program: StageProgram
    phase_matrix: NDArray[np.float64]
    area_weights: NDArray[np.float64]
    force_hessian_pos: NDArray[np.float64]
    force_hessian_neg: NDArray[np.float64]

    @property
    def area_max(self) -> float:
        """ΣS [m²], the most |A_r| can be."""
        return float(self.area_weights.sum())

    @classmethod
    def from_program(cls, program: StageProgram,
                     to_posture: NDArray[np.float64]) -> RemainderBound:
        """B for NP(j) in coordinates y with θ = ``to_posture`` y + const."""
        f = program.force
        pos, neg = _split_force_hessian(f.a, f.c, f.f)
        force_jacobian = to_posture[1:3]  # θ3, θ4 against y
        return cls(
            program=program,
            phase_matrix=SEGMENT_DIRECTION_MATRIX @ to_posture,
            area_weights=np.abs(program.frontal_area_m2),
            force_hessian_pos=force_jacobian.T @ pos @ force_jacobian,
            force_hessian_neg=force_jacobian.T @ neg @ force_jacobian,
        )

    def force_range(self, force_centre: NDArray[np.float64],
                    force_gradient_centre: NDArray[np.float64],
                    half: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                        NDArray[np.float64]]:
        """Bounds on F over boxes c ± h from F(c) (n,) and ∇F(c) (n, 3) [N].

        F(c + d) = F(c) + ∇F(c)·d + ½dᵀ(H₊ − H₋)d exactly, and over |d| ≤ h,
        0 ≤ ½dᵀH₊d ≤ ½ hᵀ|H₊|h (likewise H₋).
        """
        linear = np.abs(force_gradient_centre) @ half
        return (force_centre - linear - 0.5 * half @ np.abs(self.force_hessian_neg) @ half,
                force_centre + linear + 0.5 * half @ np.abs(self.force_hessian_pos) @ half)

    def curvatures(self, force_lo: NDArray[np.float64],
                   force_hi: NDArray[np.float64]) -> NDArray[np.float64]:
        """(max|k_A|, s⁺, s⁻) per box, shape (n, 3), from F's range; |A_r| ≤ ΣS (3.5).

        k_A = α2u2 − α1u1 and s = β2u2 − β1u1 are affine in (A_r, F):
        k_A = α2c2 − α1c1 + (α1² + α2²)A_r + (α1β1 + α2β2)F and
        s = β2c2 − β1c1 + (α1β1 + α2β2)A_r + (β1² + β2²)F, so each ranges over
        its value at the middle of the (A_r, F) rectangle ± the slopes times
        its half-sides.
        """
        p = self.program
        a1, b1, a2, b2 = p.drag_factor, p.friction_factor, p.lift_factor, p.force_factor
        area_half = self.area_max
        force_mid, force_half = 0.5 * (force_hi + force_lo), 0.5 * (force_hi - force_lo)
        cross = a1 * b1 + a2 * b2
        k_mid = a2 * p.normal_offset - a1 * p.along_offset + cross * force_mid
        k_half = (a1 * a1 + a2 * a2) * area_half + abs(cross) * force_half
        s_mid = b2 * p.normal_offset - b1 * p.along_offset + (b1 * b1 + b2 * b2) * force_mid
        s_half = abs(cross) * area_half + (b1 * b1 + b2 * b2) * force_half
        out = np.empty(force_mid.shape + (3,))
        out[..., 0] = np.abs(k_mid) + k_half
        out[..., 1] = np.maximum(s_mid + s_half, 0.0)
        out[..., 2] = np.maximum(s_half - s_mid, 0.0)
        return out

    def __call__(self, step: NDArray[np.float64], force_gradient: NDArray[np.float64],
                 curvatures: NDArray[np.float64]) -> NDArray[np.float64]:
        """B(d) [m²/s²] for steps d (..., 3) from points where ∇F = ``force_gradient``
        (..., 3), with (max|k_A|, s⁺, s⁻) = ``curvatures`` (..., 3) of their box."""
        phase_step = step @ self.phase_matrix.T
        area_first = np.abs(phase_step) @ self.area_weights
        area_second = (phase_step * phase_step) @ self.area_weights
        h_pos = _dot(step @ self.force_hessian_pos, step)
        h_neg = _dot(step @ self.force_hessian_neg, step)
        force_first = np.abs(_dot(step, force_gradient)) + h_pos + h_neg
        p = self.program
        e1 = abs(p.drag_factor) * area_first + abs(p.friction_factor) * force_first
        e2 = abs(p.lift_factor) * area_first + abs(p.force_factor) * force_first
        return 2.0 * (e1 * e1 + e2 * e2 + curvatures[..., 0] * area_second
                      + curvatures[..., 1] * h_pos + curvatures[..., 2] * h_neg)


def _eliminated(momentum_coefficients: NDArray[np.float64],
                box_width_rad: NDArray[np.float64]) -> int:
    """The angle k to eliminate: the one whose box the constraint sweeps most.

    Largest |w_k|·(range of θ_k) among the angles with |w_k| ≥ max|w|/4 (so
    |a| ≤ 4 keeps the reduced problem well scaled): its slab is then wide
    against the reduced box and few sub-boxes miss it. Without any width,
    the largest |w_k|.
    """
    weight = np.abs(momentum_coefficients).tolist()
    smallest = 0.25 * max(weight)
    sweep = [w * d if w >= smallest else 0.0 for w, d in zip(weight, box_width_rad.tolist(),
                                                              strict=True)]
    return sweep.index(max(sweep)) if max(sweep) > 0 else weight.index(max(weight))


class _Reduced:
    """NP(j) in the three free angles y, with θ_k eliminated: θ = T y + t0."""

    def __init__(self, program: StageProgram) -> None:
        w = program.momentum_coefficients
        self.program = program
        k = self.k = _eliminated(w, program.upper_rad - program.lower_rad)
        free = self.free = _FREE[k]
        a = self.a = -w[free] / w[k]
        self.lower, self.upper = program.lower_rad[free], program.upper_rad[free]
        self.to_posture = _SELECT[k].copy()
        self.to_posture[k] = a
        k_offset = float(program.previous_posture_rad[k] - a @ program.previous_posture_rad[free])
        self.posture_offset = np.zeros(4)
        self.posture_offset[k] = k_offset
        low, high = float(program.lower_rad[k]) - k_offset, float(program.upper_rad[k]) - k_offset
        self._planes = np.array([low, high])
        self._slab_tol = 1e-12 * (abs(low) + abs(high) + 1.0)
        edge_slope = a[_EDGE_AXIS]
        self._edge_crosses = edge_slope != 0  # an edge parallel to the slab has no crossing
        self._inverse_edge_slope = np.divide(1.0, edge_slope, out=np.zeros(12),
                                             where=self._edge_crosses)
        # φ2..φ5 of Eq. (3.5) affine in y; F of Eq. (3.6) a quadratic ½yᵀHy + l·y + F0 in y.
        phase_matrix = SEGMENT_DIRECTION_MATRIX @ self.to_posture
        self.phase_matrix_t = phase_matrix.T
        self.phase_offset = SEGMENT_DIRECTION_MATRIX[:, k] * k_offset + SEGMENT_DIRECTION_OFFSET
        self.area_weights = program.frontal_area_m2
        self.area_phase = self.area_weights[:, None] * phase_matrix
        f = program.force
        t3, t4 = float(self.posture_offset[1]), float(self.posture_offset[2])  # θ3, θ4 at y = 0
        jacobian = self.to_posture[1:3]
        self.force_hessian = jacobian.T @ _force_hessian(f.a, f.c, f.f) @ jacobian
        self.force_linear = jacobian.T @ np.array([2 * f.a * t3 + f.b + f.f * t4,
                                                   2 * f.c * t4 + f.e + f.f * t3])
        self.force_constant = (f.a * t3 + f.b) * t3 + (f.c * t4 + f.e) * t4 + f.f * t3 * t4 + f.h

    def posture(self, y: NDArray[np.float64]) -> NDArray[np.float64]:
        return y @ self.to_posture.T + self.posture_offset

    def remainder_bound(self) -> RemainderBound:
        """B of :class:`RemainderBound` in the reduced coordinates y."""
        return RemainderBound.from_program(self.program, self.to_posture)

    def evaluate(self, y: NDArray[np.float64]) -> tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
            NDArray[np.float64]]:
        """v² [m²/s²], ∂v²/∂y, F [N] and ∂F/∂y at reduced points y (..., 3)."""
        p = self.program
        phase = y @ self.phase_matrix_t + self.phase_offset
        area = np.sin(phase) @ self.area_weights
        d_area = np.cos(phase) @ self.area_phase
        d_force = y @ self.force_hessian + self.force_linear
        force = 0.5 * _dot(d_force + self.force_linear, y) + self.force_constant
        u1 = p.along_offset - p.drag_factor * area - p.friction_factor * force
        u2 = p.normal_offset + p.lift_factor * area + p.force_factor * force
        k_area = 2.0 * (p.lift_factor * u2 - p.drag_factor * u1)
        k_force = 2.0 * (p.force_factor * u2 - p.friction_factor * u1)
        gradient = k_area[..., None] * d_area + k_force[..., None] * d_force
        return u1 * u1 + u2 * u2, gradient, force, d_force

    def polish(self, q: float, y: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """A local climb (SLSQP) from a feasible y with v² = q; the better of the two.

        In the reduced coordinates the box and the slab are linear
        inequalities, so every point SLSQP returns that keeps to them (checked,
        after clipping into the box) meets the constraint exactly.
        """
        def objective(point: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
            value, gradient, _, _ = self.evaluate(point)
            return -float(value), -gradient

        low, high = float(self._planes[0]), float(self._planes[1])
        result = minimize(objective, y, jac=True, method="SLSQP",
                          bounds=list(zip(self.lower, self.upper, strict=True)),
                          constraints=[{"type": "ineq", "fun": lambda p: p @ self.a - low,
                                        "jac": lambda p: self.a},
                                       {"type": "ineq", "fun": lambda p: high - p @ self.a,
                                        "jac": lambda p: -self.a}],
                          options={"ftol": 1e-15, "maxiter": 50})
        climbed = np.clip(result.x, self.lower, self.upper)
        inside = low - self._slab_tol <= climbed @ self.a <= high + self._slab_tol
        value = float(self.evaluate(climbed)[0])
        return (value, climbed) if inside and value > q else (q, y)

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
        deltas = np.empty((n, _VERTICES, 3))
        deltas[:, :8] = corners
        crossings = deltas[:, 8:].reshape(n, 2, 12, 3)
        crossings[:] = edges_fixed
        crossings[:, :, _EDGE_ROWS, _EDGE_AXIS] = np.minimum(np.maximum(step, -limit), limit)
        corner_slab = at_centre[:, None] + corners @ self.a
        feasible = np.empty((n, _VERTICES), dtype=bool)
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

    - about the best vertex p: v²(p) + max(0, max_V [g_p·(v − p) + ½B(v − p)]);
    - about the centre c: v²(c) + max_V [g_c·(v − c) + ½B(v − c)].

    A convex function of the step peaks over the polytope at one of its
    vertices, so each is a bound over the whole polytope. The first proves
    a vertex optimum (the common case: F pushes to a box end) on a coarse
    box; the second takes over near an optimum inside a face or edge.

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
    closed_bound, open_bound, evaluated, exhausted, polished = -np.inf, -np.inf, 0, True, False
    for _level in range(_MAX_LEVELS):
        deltas, feasible = reduced.vertices(centre, half)
        rows = np.flatnonzero(feasible.any(axis=1))
        if rows.size == 0:
            open_bound, exhausted = -np.inf, False
            break
        centre, deltas, feasible = centre[rows], deltas[rows], feasible[rows]
        n, evaluated = centre.shape[0], evaluated + centre.shape[0]
        # v², gradients and F at every feasible vertex (m of them, by box) and every centre
        box_of, vertex_of = np.nonzero(feasible)
        m = box_of.size
        points = np.concatenate([centre[box_of] + deltas[box_of, vertex_of], centre])
        q, g, force, force_g = reduced.evaluate(points)
        vertex_q = np.full((n, _VERTICES), -np.inf)
        vertex_q[box_of, vertex_of] = q[:m]
        pair = np.empty((n, _VERTICES), dtype=np.intp)
        pair[box_of, vertex_of] = np.arange(m)
        top = pair[np.arange(n), np.argmax(vertex_q, axis=1)]  # each box's best vertex
        top_q = q[top]
        i = int(np.argmax(top_q))
        if top_q[i] > best_q:
            best_q, best_y = float(top_q[i]), points[top[i]].copy()
        tolerance_q = tolerance_mps * np.sqrt(max(best_q, 0.0))  # half of 2v·tol: a margin
        curvatures = remainder.curvatures(*remainder.force_range(force[m:], force_g[m:], half))
        # both bounds at once, per feasible vertex: about its box's best vertex, then centre
        reference = np.concatenate([top[box_of], m + box_of])
        excess = _taylor_excess(np.concatenate([points[:m], points[:m]]) - points[reference],
                                g[reference], force_g[reference],
                                np.concatenate([curvatures[box_of], curvatures[box_of]]),
                                remainder)
        per_box = np.full((2, n, _VERTICES), -np.inf)
        per_box[0, box_of, vertex_of] = excess[:m]
        per_box[1, box_of, vertex_of] = excess[m:]
        per_box = per_box.max(axis=2)
        bound = np.minimum(top_q + np.maximum(per_box[0], 0.0), q[m:] + per_box[1])
        keep = bound > best_q + tolerance_q
        if not np.all(keep):
            closed_bound = max(closed_bound, float(bound[~keep].max()))
        if not np.any(keep):
            open_bound, exhausted = -np.inf, False
            break
        open_bound = float(bound[keep].max())
        centre = centre[keep]
        if not polished:  # a first open level: the optimum may be inside, climb to it now
            best_q, best_y = reduced.polish(best_q, best_y)
            polished = True
        if centre.shape[0] * _PIECES**3 > box_budget:
            break
        centre, half = _split(centre, half, _PIECES)
    upper = max(closed_bound, open_bound, best_q)
    if upper > best_q:  # the optimum is not a vertex found: climb to it from the best one
        best_q, best_y = reduced.polish(best_q, best_y)
    theta = np.clip(reduced.posture(best_y), program.lower_rad, program.upper_rad)
    gap = float(np.sqrt(upper) - np.sqrt(best_q))
    if exhausted and gap > tolerance_mps:
        logger.warning("stage %d: NOT PROVED: the certified search stopped at its budget "
                       "(%d boxes) with a gap of %.3g m/s > %.3g m/s; the posture is the best "
                       "found, not a proved optimum", program.stage, evaluated, gap,
                       tolerance_mps)
    return StageOptimum(posture_rad=theta, gap_mps=gap, boxes=evaluated)


def _taylor_excess(steps: NDArray[np.float64], gradient: NDArray[np.float64],
                   force_gradient: NDArray[np.float64], curvatures: NDArray[np.float64],
                   remainder: RemainderBound) -> NDArray[np.float64]:
    """g·d + ½B(d) for steps d (k, 3) from references with gradients g, ∇F (k, 3)."""
    return _dot(steps, gradient) + 0.5 * remainder(steps, force_gradient, curvatures)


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
