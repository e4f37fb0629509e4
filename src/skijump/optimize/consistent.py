"""Beyond the paper: a physically consistent optimum of the whole take-off.

``optimize.model = "consistent"`` (docs/model.md, "Consistent model: beyond
the paper"). One optimal-control problem over the whole take-off instead of
the paper's n greedy stages, in which the physics holds by construction:

- the skis stay on the table until the edge (t = T, the paper's fixed take-off
  duration); the ankle slides along it at a constant height, so the centre of
  mass is the posture's, c = ankle + r(θ) with r from the body chain and the
  session's segment parameters (:func:`skijump.core.body.chain_weights`), and
  its velocity is the posture's rate J(θ)θ̇ plus the skis' speed along the table;
- the normal force is what Newton's second law needs for that motion,
  F = m(c̈_y + g cos α) − L, with drag D and lift L = K D of (3.3)/(3.4) on the
  centre of mass's speed along the table, friction −μF along the table;
- 0 ≤ F ≤ F_cap(θ3, θ4), the force capacity: the fitted (3.6) lifted by the
  smallest constant that makes the filmed motion feasible (:func:`capacity_margin`);
- the centre of pressure stays between heel and toe (:data:`FOOT_ON_SKI_M`; widened
  node by node to the film's only where film and plate cannot be reconciled with it,
  ``filmed_within_foot``),
  from the angular momentum about the centre of mass, Ḣ = (p − c) × (−μF, F)
  (air forces through the centre of mass): this replaces assumption (3.7);
- joint angles within :data:`ANATOMICAL_RANGE_DEG` and the filmed force domain,
  joint rates, accelerations and jerks within the filmed maxima times
  :data:`RATE_FACTOR` (at least :data:`RATE_FLOOR`).

The filmed motion is put through the same model first: the transcription's
trajectory nearest the film whose force is the plate's (film and plate
reconciled by least squares, since twice-differentiated film is noise, with the centre of
pressure under the foot where that stays within the film's noise); the capacity's lift and
every widened bound are set from it, so it is a feasible start.

Direct transcription on :data:`GRID_INTERVALS` intervals: the posture's
third derivative (jerk) is constant in each interval, so θ, θ̇, θ̈ are exact
polynomials and the force is continuous; the centre of mass's speed along the
table is integrated by the trapezoidal rule. Solved by IPOPT (casadi), warm
started from the filmed motion, which is feasible by construction, and from
the other starts of :data:`STARTS` (the rest skipped once two have ended at
the same point); the best is a *local* optimum, and never
below the filmed take-off's objective (the filmed motion is kept when no start
beats it).
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from skijump.core.body import (  # FOOT_ON_SKI_M: heel and toe; widened only as _solve says
    CHAIN_POINTS,
    FOOT_ON_SKI_M,
    LANDMARKS,
    POSTURE_KEYS,
    SEGMENTS,
    SegmentParameters,
    chain_weights,
)
from skijump.core.model import frontal_area, normal_force, posture_at
from skijump.core.records import (
    ConsistentMotion,
    ConsistentSolution,
    ConsistentStart,
    ConsistentWarmStart,
    FitResult,
    ForceCoefficients,
    StagedSolution,
)
from skijump.core.settings import Objective
from skijump.errors import OptimizeError
from skijump.optimize.model import ANGLE_RATES

logger = logging.getLogger(__name__)

__all__ = [
    "ANATOMICAL_RANGE_DEG",
    "FOOT_ON_SKI_M",
    "GRID_INTERVALS",
    "OBJECTIVES",
    "RATE_FACTOR",
    "RATE_FLOOR",
    "SKIPPED",
    "STARTS",
    "WARM_START",
    "NODE_OUTPUTS",
    "capacity_margin",
    "integrate_jerk",
    "model_parameters",
    "node_functions",
    "solve_consistent",
    "toe_behind_edge",
]

#: Intervals of the time grid over the take-off (a 0.2 s take-off: 6.7 ms; the film's 200 fps
#: is 5 ms). On the samples 80 intervals move the optimum's speed by 3 mm/s or less where the
#: starts end in the same local optimum (docs/model.md, bench/consistent_bench.py --grids).
GRID_INTERVALS = 30

#: Anatomical joint ranges [deg] (θ2..θ5, MODEL.md's angles): generous limits of a jumper in
#: ski boots, our assumption (docs/model.md); the filmed motion widens them where it goes beyond.
ANATOMICAL_RANGE_DEG: dict[str, tuple[float, float]] = {
    "ankle": (45.0, 120.0),  # shank to ski: boots stop dorsiflexion near 45° of lean
    "knee": (40.0, 180.0),  # no hyperextension
    "hip": (25.0, 200.0),
    "neck": (80.0, 220.0),
}

#: Joint rates, accelerations and jerks may reach this many times the filmed maximum ...
RATE_FACTOR = 1.5
#: ... and at least these [rad/s, rad/s², rad/s³] (joints that hardly move on the film; the
#: jerk, the transcription's control, is bounded only to keep the program bounded).
RATE_FLOOR: tuple[float, float, float] = (2.0, 60.0, 5000.0)

#: The force capacity is lifted above the largest force the filmed motion needs by this [N],
#: so that the warm start is strictly feasible.
CAPACITY_SLACK_N = 1.0

#: The objective at the edge: (v1, v2) [m/s] (casadi) → the value to maximise. "distance" is
#: the flight stage's (skijump.flight), which pipeline passes in as ``edge_objective``.
EdgeObjective = Callable[[Any, Any], Any]


def _speed(v1: Any, v2: Any) -> Any:
    """|v| at the edge [m/s]: the objective "speed" (the paper's, for the whole take-off)."""
    import casadi

    return casadi.sqrt(v1 * v1 + v2 * v2)


#: Objectives by name (``optimize.objective``); "distance" is filled in by the caller.
OBJECTIVES: dict[Objective, EdgeObjective] = {Objective.SPEED: _speed}

#: The starts, in order: the filmed motion (feasible by construction), the paper's motion law
#: from θ⁰ to the staged optimum's final posture, and the filmed motion played 15 % faster
#: (then held). Once two starts have ended at the same point (:data:`AGREE_OBJECTIVE`,
#: :data:`AGREE_POSTURE_RAD`) the rest are skipped, and reported as such.
STARTS: tuple[str, ...] = ("filmed", "paper-law", "filmed-faster")

#: The start of a draw warm-started from a nominal solution (``solve_consistent(..., warm=)``):
#: the nominal's optimum; the multi-start over :data:`STARTS` runs only where it fails.
WARM_START = "nominal"

#: Two starts end at the same point when their objectives differ by at most this (relative) ...
AGREE_OBJECTIVE = 1e-6
#: ... and their postures by at most this at every node [rad].
AGREE_POSTURE_RAD = 1e-3

#: The status of a start that was not run, because two before it ended at the same point.
SKIPPED = "skipped: two starts before it ended at the same point"

#: IPOPT through casadi: quiet, exact derivatives (built node by node, :func:`_program`), a cap
#: on iterations (a start that hits it is reported as such), and a barrier parameter that
#: starts at 1e-3 instead of IPOPT's 0.1: every start is near a feasible motion, and on the
#: samples this takes 30-40 iterations a start instead of up to 80, to the same optima
#: (bench/README.md, "consistent"). The parameters' multipliers (``calc_lam_p``) are not
#: computed after a solve: nothing reads them.
_IPOPT: dict[str, Any] = {"print_time": False, "calc_lam_p": False,
                          "ipopt": {"print_level": 0, "sb": "yes", "max_iter": 300, "tol": 1e-8,
                                    "mu_init": 1e-3}}

#: The node-by-node derivatives share their common subexpressions (a third fewer operations).
_CSE: dict[str, Any] = {"cse": True}

#: IPOPT's statuses of a solved program.
_SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")

#: A start's end counts as feasible when no constraint is off by more than this (scaled).
FEASIBILITY_TOL = 1e-6

#: The moment [N·m] by which the table's force may miss the foot: where F is tiny the centre
#: of pressure means nothing, so the constraint is heel·F − ε ≤ F·p_x ≤ toe·F + ε.
COP_MOMENT_SLACK_NM = 5.0

#: Reconciling film and plate: the filmed posture's error (digitising after the low-pass,
#: our assumption) and the plate's force error, per node (docs/model.md) ...
FILM_POSTURE_SD_DEG = 0.5
PLATE_FORCE_SD_N = 25.0
#: ... and the jerk a smooth take-off needs, against which the reconciled jerk is penalised
#: (θ̈ of 50 rad/s² changing over 0.025 s), so that it does not wiggle between the nodes.
TYPICAL_JERK_RADPS3 = 2000.0

#: The joints whose torque the optimum may not raise beyond the filmed take-off's (ankle, knee,
#: hip: indices into the posture and the torques; the neck's is small and left free) ...
TORQUE_BOUNDED_JOINTS: tuple[int, ...] = (0, 1, 2)
#: ... beyond this factor of the filmed motion's peak |τ| at that joint (beyond the paper,
#: docs/model.md): the strength the athlete showed on film, as F ≤ F_cap is the push she
#: showed on the plate. 1.0: no stronger than filmed. A strength test would bound it better;
#: without one the optimum asked 1.0-1.5 kN·m at the hip of the 62 kg samples (16-23 N·m/kg
#: over both legs), far beyond what their film shows.
TORQUE_FACTOR = 1.0
#: Added to each joint's bound [N·m], so that the filmed motion, the first start, is strictly
#: feasible.
TORQUE_SLACK_NM = 1.0
#: Path constraints a node: F ≥ 0, F ≤ F_cap, the foot's heel and toe, and each bounded
#: joint's torque from above and below.
_PATH_ROWS = 4 + 2 * len(TORQUE_BOUNDED_JOINTS)

#: The reconciliation with the centre of pressure under the foot is kept only when its posture
#: stays within this RMS of the film [deg] (twice the film's assumed error); else the film
#: is reconciled without the foot and the foot widened (docs/model.md).
BALANCED_POSTURE_RMS_DEG = 2.0 * FILM_POSTURE_SD_DEG

#: The session's numbers the model takes as casadi parameters (name, size), so that one
#: compiled program serves every session of a process. The centre of mass, the angular
#: momentum and the joint torques use the chain's sums regrouped by direction
#: (:func:`mass_weighted_chain`, :func:`joint_torque_sums`), which make the program's
#: derivatives several times cheaper than the chain's body-by-body sums.
_PARAMETERS: tuple[tuple[str, int], ...] = (
    ("inertia", 6), ("arm", 2), ("force", 6), ("lift_n", 1), ("area", 4), ("total_mass", 1),
    ("gravity", 1), ("incline", 1), ("mu", 1), ("rho", 1), ("surface_y", 1), ("com_weights", 6),
    ("com_skis", 2), ("momentum", 36), ("torque_q", 4 * 36), ("torque_r", 4 * 6))
_N_PARAMETERS = sum(size for _, size in _PARAMETERS)


def mass_weighted_chain(weights_m: NDArray[np.float64], mass_kg: NDArray[np.float64],
                        ski_com_m: NDArray[np.float64]
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The chain's centre of mass and angular momentum in the six directions φ2..φ7.

    With every segment's centre of mass ρ_i = Σ_j w_ij e(φ_j) from the ankle
    (:func:`skijump.core.body.chain_weights`, Eq. (2.2)) and the skis' at s:

    - c = c_s + Σ_j W_j e(φ_j), W_j = Σ_i m_i w_ij / M, c_s = m_1 s / M;
    - Σ_i m_i (ρ_i − c) × (ρ̇_i − ċ) = Σ_i m_i ρ_i × ρ̇_i − M c × ċ
      = Σ_jk Q_jk φ̇_k cos(φ_j − φ_k) − M Σ_k W_k φ̇_k (c_s · e(φ_k)),
      Q_jk = Σ_i m_i w_ij w_ik − M W_j W_k (e(φ_j) × e(φ_k)⊥ = cos(φ_j − φ_k); the
      skis do not turn: ρ̇_1 = 0).

    The same sums as the chain, regrouped once per session so that the
    consistent model's program is small (docs/model.md).

    Parameters
    ----------
    weights_m
        The chain's weights [m], shape ``(len(CHAIN_POINTS), 6)``.
    mass_kg
        Segment masses m_1..m_7 [kg], shape ``(7,)``, the skis first.
    ski_com_m
        The skis' centre of mass from the ankle [m], shape ``(2,)``.

    Returns
    -------
    tuple of numpy.ndarray
        W [m] ``(6,)``, c_s [m] ``(2,)`` and Q [kg·m²] ``(6, 6)``.
    """
    mass = np.asarray(mass_kg, dtype=np.float64)
    total = float(mass.sum())
    rows = np.stack([weights_m[CHAIN_POINTS.index(f"com_{name}")] for name in SEGMENTS[1:]])
    com_weights = mass[1:] @ rows / total
    com_skis = mass[0] * np.asarray(ski_com_m, dtype=np.float64) / total
    momentum = np.einsum("i,ij,ik->jk", mass[1:], rows, rows) \
        - total * np.outer(com_weights, com_weights)
    return com_weights, com_skis, momentum


#: The bodies beyond each joint (segment indices, the skis 0): ankle, knee, hip, neck.
DISTAL_BODIES: tuple[tuple[int, ...], ...] = ((1, 2, 3, 4, 5, 6), (2, 3, 4, 5, 6), (3, 4, 5, 6),
                                             (4,))
#: The chain point each joint is at ("" for the ankle, the chain's origin).
JOINT_POINTS: tuple[str, ...] = ("", "knee", "hip", "shoulder")


def joint_torque_sums(weights_m: NDArray[np.float64], mass_kg: NDArray[np.float64]
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The inverse dynamics' sums of each joint, regrouped by direction once per session.

    τ_J = Σ_b∈B_J [I_b φ̈_b + m_b (ρ_b − P_J) × (a_b − g)] over the bodies B_J beyond
    joint J (:data:`DISTAL_BODIES`), with ρ_b = Σ_j w_bj e(φ_j) and the joint P_J =
    Σ_j v_Jj e(φ_j) (:func:`skijump.core.body.chain_weights`), a_b = ρ̈_b + a_ankle and
    e(φ_j) × ë(φ_k) = φ̈_k cos(φ_j − φ_k) − φ̇_k² sin(φ_k − φ_j), is

        τ_J = Σ_b I_b φ̈_b + Σ_jk R_Jjk [φ̈_k cos(φ_j − φ_k) − φ̇_k² sin(φ_k − φ_j)]
              + (Σ_j r_Jj e(φ_j)) × (a_ankle − g),

    R_Jjk = Σ_b m_b (w_bj − v_Jj) w_bk, r_Jj = Σ_b m_b (w_bj − v_Jj): the same sums as the
    body-by-body recursion, far fewer operations in the program (docs/model.md).

    Parameters
    ----------
    weights_m
        The chain's weights [m], shape ``(len(CHAIN_POINTS), 6)``.
    mass_kg
        Segment masses m_1..m_7 [kg], shape ``(7,)``, the skis first.

    Returns
    -------
    tuple of numpy.ndarray
        R [kg·m²] ``(4, 6, 6)`` and r [kg·m] ``(4, 6)``, joints ankle..neck.
    """
    mass = np.asarray(mass_kg, dtype=np.float64)
    quadratic, linear = np.zeros((4, 6, 6)), np.zeros((4, 6))
    for joint, (bodies, point) in enumerate(zip(DISTAL_BODIES, JOINT_POINTS, strict=True)):
        at = np.zeros(6) if not point else weights_m[CHAIN_POINTS.index(point)]
        for b in bodies:
            body = weights_m[CHAIN_POINTS.index(f"com_{SEGMENTS[b]}")]
            quadratic[joint] += mass[b] * np.outer(body - at, body)
            linear[joint] += mass[b] * (body - at)
    return quadratic, linear


def model_parameters(segments: SegmentParameters, *, inertia_kgm2: NDArray[np.float64],
                     force: NDArray[np.float64], capacity_lift_n: float,
                     frontal_area_m2: NDArray[np.float64], total_mass_kg: float,
                     gravity_mps2: float, incline_rad: float, friction_coefficient: float,
                     air_density_kgpm3: float, surface_y_m: float) -> NDArray[np.float64]:
    """The numbers of one session that :func:`node_functions` takes, as one vector.

    Parameters
    ----------
    segments
        The segment parameters (masses [kg], lengths [m], arm offsets [rad], the skis'
        centre of mass [m]).
    inertia_kgm2
        Moments of inertia of B2..B7 about their centres of mass [kg·m²], shape ``(6,)``.
    force
        The six coefficients of (3.6) [N per rad^k] (the capacity; zeros where unused).
    capacity_lift_n
        δ of F_cap = F_fit + δ [N].
    frontal_area_m2
        S2..S5 of (3.5) [m²].
    total_mass_kg, gravity_mps2, incline_rad, friction_coefficient, air_density_kgpm3
        M [kg], g [m/s²], α [rad], μ [-], ρ [kg/m³].
    surface_y_m
        The table surface relative to the ankle, perpendicular to it [m] (< 0).
    """
    weights = chain_weights(segments)
    com_weights, com_skis, momentum = mass_weighted_chain(weights, segments.mass_kg,
                                                          segments.ski_com_m)
    torque_q, torque_r = joint_torque_sums(weights, segments.mass_kg)
    parts = {
        "inertia": inertia_kgm2, "arm": segments.arm_offset_rad, "force": force,
        "lift_n": [capacity_lift_n], "area": frontal_area_m2, "total_mass": [total_mass_kg],
        "gravity": [gravity_mps2], "incline": [incline_rad], "mu": [friction_coefficient],
        "rho": [air_density_kgpm3], "surface_y": [surface_y_m], "com_weights": com_weights,
        "com_skis": com_skis, "momentum": momentum.T,  # column-major, as casadi reshapes
        "torque_q": torque_q.transpose(0, 2, 1), "torque_r": torque_r}
    return np.concatenate([np.asarray(parts[name], dtype=np.float64).ravel()
                           for name, _ in _PARAMETERS])


def _parameter_values(fit: FitResult, capacity_lift_n: float, surface_y_m: float
                      ) -> NDArray[np.float64]:
    """The session's :data:`_PARAMETERS` as one vector (:func:`model_parameters`)."""
    problem = fit.problem
    return model_parameters(
        fit.segments, inertia_kgm2=problem.inertia_kgm2, force=problem.force.as_array(),
        capacity_lift_n=capacity_lift_n, frontal_area_m2=problem.frontal_area_m2,
        total_mass_kg=problem.total_mass_kg, gravity_mps2=problem.gravity_mps2,
        incline_rad=problem.table_inclination_rad,
        friction_coefficient=problem.friction_coefficient,
        air_density_kgpm3=problem.air_density_kgpm3, surface_y_m=surface_y_m)


def _split(p: Any) -> dict[str, Any]:
    out, i = {}, 0
    for name, size in _PARAMETERS:
        out[name] = p[i:i + size]
        i += size
    return out


#: The rows of :func:`node_functions`'s outputs, in order (``full`` has all, ``node`` the
#: first eight): F [N], F_cap [N], v2 = ċ_y [m/s], c_x, c_y from the ankle [m], a1 = v̇1
#: [m/s²], F (p_x − c_x) [N·m], ċ_x [m/s] and the joint torques ankle..neck [N·m].
NODE_OUTPUTS: tuple[str, ...] = ("force_n", "capacity_n", "v2_mps", "com_x_m", "com_y_m",
                                 "a1_mps2", "lever_nm", "com_vx_mps", "torque_ankle_nm",
                                 "torque_knee_nm", "torque_hip_nm", "torque_neck_nm")
# Row indices of the node function's outputs.
_F, _CAP, _V2, _CX, _CY, _A1, _LEVER, _VX = range(8)
_TORQUES = slice(8, 12)


def node_functions() -> tuple[Any, Any]:
    """The model at one node, (θ, θ̇, θ̈, v1, K, parameters) → :data:`NODE_OUTPUTS`.

    casadi Functions ``node`` (the first eight rows) and ``full`` (all), of the
    posture θ2..θ5 [rad], its rate [rad/s] and acceleration [rad/s²], the centre
    of mass's speed along the table v1 [m/s], the lift/drag ratio K [-] and
    :func:`model_parameters`; the module docstring has the physics. The sample
    generator (tools/samplegen) balances its motions with the same expressions.
    """
    return _node_functions()


@functools.cache
def _node_functions() -> tuple[Any, Any]:
    """:func:`node_functions`, built once per process."""
    import casadi

    theta, omega, alpha = (casadi.SX.sym(name, 4) for name in ("theta", "omega", "alpha"))
    v1, k_ratio = casadi.SX.sym("v1"), casadi.SX.sym("K")
    p_all = casadi.SX.sym("p", _N_PARAMETERS)
    p = _split(p_all)
    m, g, incline = p["total_mass"], p["gravity"], p["incline"]
    mu, rho = p["mu"], p["rho"]

    def rate(expr: Any) -> Any:  # d/dt of an expression in θ, θ̇ (θ̈ = α)
        return casadi.jtimes(expr, theta, omega) + casadi.jtimes(expr, omega, alpha)

    # The centre of mass and the angular momentum about it (mass_weighted_chain).
    phi = casadi.mtimes(ANGLE_RATES, theta) + casadi.vertcat(0.0, np.pi, 0.0, np.pi, p["arm"])
    spin = casadi.mtimes(ANGLE_RATES, omega)  # φ̇2..φ̇7
    cos_phi, sin_phi = casadi.cos(phi), casadi.sin(phi)
    com_weights, com_skis = p["com_weights"], p["com_skis"]
    com = com_skis + casadi.vertcat(casadi.dot(com_weights, cos_phi),
                                    casadi.dot(com_weights, sin_phi))
    com_rate = casadi.jtimes(com, theta, omega)
    com_acc = rate(com_rate)
    q = casadi.reshape(p["momentum"], 6, 6)
    cos_diff = casadi.mtimes(cos_phi, cos_phi.T) + casadi.mtimes(sin_phi, sin_phi.T)
    # H = Σ I_i ω_i + Σ_jk Q_jk φ̇_k cos(φ_j − φ_k) − M Σ_k W_k φ̇_k (c_s · e(φ_k)).
    momentum = casadi.dot(p["inertia"], spin) + casadi.sum1(casadi.mtimes(q * cos_diff, spin)) \
        - m * casadi.dot(com_weights * spin, com_skis[0] * cos_phi + com_skis[1] * sin_phi)
    area = frontal_area(theta, p["area"])  # (3.5)
    drag = rho * area * v1 * v1 / 2.0  # (3.3)'s ρ A_r v1²/2
    lift = k_ratio * drag  # (3.4)'s K ρ v1² A_r / 2
    force = m * (com_acc[1] + g * casadi.cos(incline)) - lift  # Newton's second law, ⊥ table
    coefficients = ForceCoefficients(*(p["force"][i] for i in range(6)))
    cap = normal_force(theta[1], theta[2], coefficients) + p["lift_n"]  # (3.6) + δ
    a1 = (-mu * force - drag) / m + g * casadi.sin(incline)  # the centre of mass, along
    # Ḣ = F (p_x − c_x) + μ F (p_y − c_y), p the centre of pressure on the table surface.
    lever = rate(momentum) - mu * force * (p["surface_y"] - com[1])  # = F (p_x − c_x)

    # Joint torques (inverse dynamics, joint_torque_sums), on the distal bodies about each
    # joint: τ = Σ_distal [I_i ω̇_i + (ρ_i − joint) × m_i (a_i − g)], air forces left out.
    ankle_acc = casadi.vertcat(a1 - com_acc[0], 0.0)  # the skis slide along the table
    gravity = casadi.vertcat(g * casadi.sin(incline), -g * casadi.cos(incline))
    spin_rate = casadi.mtimes(ANGLE_RATES, alpha)
    sin_diff = casadi.mtimes(cos_phi, sin_phi.T) - casadi.mtimes(sin_phi, cos_phi.T)
    base = ankle_acc - gravity
    torques = []
    for joint, bodies in enumerate(DISTAL_BODIES):
        quadratic = casadi.reshape(p["torque_q"][36 * joint:36 * (joint + 1)], 6, 6)
        linear = p["torque_r"][6 * joint:6 * (joint + 1)]
        reach = casadi.vertcat(casadi.dot(linear, cos_phi), casadi.dot(linear, sin_phi))
        torques.append(sum(p["inertia"][b - 1] * spin_rate[b - 1] for b in bodies)
                       + casadi.sum1(casadi.mtimes(quadratic * cos_diff, spin_rate)
                                     - casadi.mtimes(quadratic * sin_diff, spin * spin))
                       + reach[0] * base[1] - reach[1] * base[0])
    inputs = [theta, omega, alpha, v1, k_ratio, p_all]
    head = [force, cap, com_rate[1], com[0], com[1], a1, lever, com_rate[0]]
    return (casadi.Function("node", inputs, [casadi.vertcat(*head)]),
            casadi.Function("full", inputs, [casadi.vertcat(*head, *torques)]))


@dataclass(frozen=True)
class _Program:
    """The transcribed program, compiled once per (grid, objective) and process."""

    solver: Any
    value: Any  # w, parameters -> the objective at the edge
    n_path: int  # path constraints per kind (n + 1)
    n_dynamics: int
    lagrangian: Any  # w, parameters, σ, λ -> σ f + λᵀ g (to check the Hessian against)


# Layout of the program's parameters after the model's.
def _program_parameters(n: int) -> tuple[tuple[str, int], ...]:
    return (("model", _N_PARAMETERS), ("k", n + 1), ("h", 1), ("heel", n + 1), ("toe", n + 1),
            ("theta_film", 4 * (n + 1)), ("force_target", n + 1), ("tracked", n + 1),
            ("w_fit", 1), ("w_value", 1), ("torque_max", len(TORQUE_BOUNDED_JOINTS)))


def _path(out: Any, heel: Any, toe: Any, weight: Any, torque_max: Any) -> Any:
    """The path constraints (each ≥ 0, in body weights) from the node function's outputs.

    F ≥ 0, F ≤ F_cap, heel·F − ε ≤ F·p_x ≤ toe·F + ε (p_x from the ankle, ε =
    :data:`COP_MOMENT_SLACK_NM`), −τ_max ≤ τ_j ≤ τ_max for each joint of
    :data:`TORQUE_BOUNDED_JOINTS` (τ_max [N·m] in ``torque_max``'s rows, in that
    order; the torque rows in N·m per body weight, i.e. metres); ``out`` has the
    node outputs in rows (casadi, one column per node), ``heel`` and ``toe`` one
    value per column.
    """
    import casadi

    force, cap = out[_F, :], out[_CAP, :]
    moment = out[_LEVER, :] + force * out[_CX, :]  # F·p_x about the ankle
    torques = [row for k, joint in enumerate(TORQUE_BOUNDED_JOINTS)
               for row in (torque_max[k, :] - out[_TORQUES.start + joint, :],
                           torque_max[k, :] + out[_TORQUES.start + joint, :])]
    return casadi.vertcat(
        force,  # the table cannot pull
        cap - force,  # no harder than the capacity
        moment - heel * force + COP_MOMENT_SLACK_NM,  # centre of pressure ≥ heel ...
        toe * force - moment + COP_MOMENT_SLACK_NM,  # ... ≤ toe
        *torques,  # no stronger than filmed
    ) / weight


def _node_misfit(theta: Any, film: Any, force: Any, target: Any, tracked: Any) -> Any:
    """Film and plate at the nodes: Σ((θ − θ_film)/sd)² + Σ(tracked (F − F_plate)/sd)²."""
    import casadi

    return (casadi.sumsqr((theta - film) / np.radians(FILM_POSTURE_SD_DEG))
            + casadi.sumsqr((force - target) * tracked / PLATE_FORCE_SD_N))


def _jerk_misfit(jerk: Any) -> Any:
    """The reconciliation's penalty on the jerk, Σ(jerk/:data:`TYPICAL_JERK_RADPS3`)²."""
    import casadi

    return casadi.sumsqr(jerk / TYPICAL_JERK_RADPS3)


def _node_rows(out: Any, heel: Any, toe: Any, weight: Any, torque_max: Any) -> Any:
    """What each node adds to the constraints: its :func:`_path` rows and its v̇1 (row
    :data:`_PATH_ROWS`), from the node function's outputs (one column per node)."""
    import casadi

    return casadi.vertcat(_path(out, heel, toe, weight, torque_max), out[_A1, :])


def _constraints(x_nodes: Any, jerk: Any, rows: Any, h: Any) -> Any:
    """The program's constraints g from the nodes and their :func:`_node_rows`.

    The path rows kind by kind (every node's first row, then every node's second, ...),
    then the dynamics interval by interval: θ, θ̇, θ̈ exact under the interval's constant
    jerk, v1 by the trapezoidal rule on the nodes' v̇1. Linear in ``x_nodes`` (13 rows:
    θ, θ̇, θ̈, v1; one column per node), ``jerk`` (4 × n) and ``rows``; ``h`` the step [s].
    """
    import casadi

    n = jerk.shape[1]
    th, om, al, v = x_nodes[0:4, :], x_nodes[4:8, :], x_nodes[8:12, :], x_nodes[12, :]
    accel = rows[_PATH_ROWS, :]
    a, b = slice(0, n), slice(1, n + 1)
    dynamics = casadi.vertcat(
        th[:, b] - (th[:, a] + h * om[:, a] + h * h / 2 * al[:, a] + h**3 / 6 * jerk),
        om[:, b] - (om[:, a] + h * al[:, a] + h * h / 2 * jerk),
        al[:, b] - (al[:, a] + h * jerk),
        v[:, b] - v[:, a] - h / 2 * (accel[:, a] + accel[:, b]),
    )
    return casadi.vertcat(casadi.reshape(rows[:_PATH_ROWS, :].T, -1, 1),
                          casadi.reshape(dynamics, -1, 1))


def _parameter_symbol(n: int) -> tuple[Any, dict[str, Any]]:
    """The program's parameter vector (casadi MX) and its parts by :func:`_program_parameters`'
    names."""
    import casadi

    layout = _program_parameters(n)
    p_all = casadi.MX.sym("p", sum(size for _, size in layout))
    p, i = {}, 0
    for name, size in layout:
        p[name] = p_all[i:i + size]
        i += size
    return p_all, p


@functools.cache
def _program(n: int, edge_objective: EdgeObjective) -> _Program:
    """Direct transcription on n intervals (module docstring), one NLP for two uses.

    With ``w_fit = 1, w_value = 0`` and the capacity and torque rows relaxed (the foot's
    kept, or relaxed too where no balanced motion is near the film) it reconciles film and
    plate (:func:`_reconcile`); with ``w_fit = 0, w_value
    = 1`` it is the consistent optimum. The objective and constraints are expanded to one
    SX graph; the constraints' Jacobian (:func:`_jacobian`) and the Lagrangian's Hessian
    (:func:`_hessian`) are built node by node, which makes the build several times
    cheaper than casadi's own derivatives of the whole graph, and the solve no slower.
    """
    import casadi

    _, node = _node_functions()  # with the joint torques, which the path bounds
    p_all, p = _parameter_symbol(n)
    x_nodes = casadi.MX.sym("x", 13, n + 1)  # θ, θ̇, θ̈, v1 per node
    jerk = casadi.MX.sym("j", 4, n)  # the posture's third derivative per interval
    w = casadi.vertcat(casadi.reshape(x_nodes, -1, 1), casadi.reshape(jerk, -1, 1))
    th, v = x_nodes[0:4, :], x_nodes[12, :]
    model = casadi.repmat(p["model"], 1, n + 1)
    out = node.map(n + 1)(th, x_nodes[4:8, :], x_nodes[8:12, :], v, p["k"].T, model)
    split = _split(p["model"])
    rows = _node_rows(out, p["heel"].T, p["toe"].T, split["total_mass"] * split["gravity"],
                      casadi.repmat(p["torque_max"], 1, n + 1))
    g = _constraints(x_nodes, jerk, rows, p["h"])
    film = casadi.reshape(p["theta_film"], 4, n + 1)
    misfit = (_node_misfit(th, film, out[_F, :], p["force_target"].T, p["tracked"].T)
              + _jerk_misfit(jerk)) / n
    value = edge_objective(v[0, n], out[_V2, n])
    objective = p["w_fit"] * misfit - p["w_value"] * value
    nlp = casadi.Function("nlp", [w, p_all], [objective, g]).expand()
    w_sx, p_sx = casadi.SX.sym("x", w.shape[0]), casadi.SX.sym("p", p_all.shape[0])
    f_sx, _ = nlp(w_sx, p_sx)
    grad_f = casadi.Function("grad_f", [w_sx, p_sx], [f_sx, casadi.gradient(f_sx, w_sx)],
                             ["x", "p"], ["f", "grad_f_x"])
    solver = casadi.nlpsol("consistent", "ipopt", {"x": w, "f": objective, "g": g, "p": p_all},
                           {**_IPOPT, "hess_lag": _hessian(n, edge_objective),
                            "jac_g": _jacobian(n, nlp), "grad_f": grad_f})
    sigma, lam = casadi.MX.sym("lam_f"), casadi.MX.sym("lam_g", g.shape[0])
    lagrangian = casadi.Function("lagrangian", [w, p_all, sigma, lam],
                                 [sigma * objective + casadi.dot(lam, g)])
    return _Program(solver=solver, value=casadi.Function("value", [w, p_all], [value]),
                    n_path=n + 1, n_dynamics=13 * n, lagrangian=lagrangian)


def _jacobian(n: int, nlp: Any) -> Any:
    """The Jacobian of the program's constraints, node by node: (x, p) → (g, ∂g/∂x).

    The constraints (:func:`_constraints`) are linear in the nodes, the jerks and the
    nodes' own rows (:func:`_node_rows`), and each node's rows depend on that node's 13
    states alone. So ∂g/∂x = ∂g/∂x|_rows + ∂g/∂rows · blockdiag(∂rows_i/∂x_i): the first two
    from the linear map (functions of the step h only), the blocks differentiated once on
    one node and mapped (the same matrix as casadi's Jacobian of the whole program, built
    in a fraction of its time; ``nlp`` gives g itself).
    """
    import casadi

    _, node = _node_functions()
    x = casadi.SX.sym("x", 13)
    k_ratio, heel, toe = casadi.SX.sym("K"), casadi.SX.sym("heel"), casadi.SX.sym("toe")
    model = casadi.SX.sym("model", _N_PARAMETERS)
    torque_max = casadi.SX.sym("torque_max", len(TORQUE_BOUNDED_JOINTS))
    out = node(x[0:4], x[4:8], x[8:12], x[12], k_ratio, model)
    split = _split(model)
    local = _node_rows(out, heel, toe, split["total_mass"] * split["gravity"], torque_max)
    block = casadi.Function("node_jacobian", [x, k_ratio, heel, toe, model, torque_max],
                            [casadi.jacobian(local, x)], _CSE)

    x_lin, jerk_lin = casadi.SX.sym("x", 13, n + 1), casadi.SX.sym("j", 4, n)
    rows_lin, h_lin = casadi.SX.sym("rows", _PATH_ROWS + 1, n + 1), casadi.SX.sym("h")
    g_lin = _constraints(x_lin, jerk_lin, rows_lin, h_lin)
    w_lin = casadi.vertcat(casadi.reshape(x_lin, -1, 1), casadi.reshape(jerk_lin, -1, 1))
    linear = casadi.Function("linear", [h_lin], [
        casadi.jacobian(g_lin, w_lin), casadi.jacobian(g_lin, casadi.reshape(rows_lin, -1, 1))])

    n_w = 13 * (n + 1) + 4 * n
    w = casadi.MX.sym("x", n_w)
    p_all, p = _parameter_symbol(n)
    nodes = casadi.reshape(w[:13 * (n + 1)], 13, n + 1)
    blocks = block.map(n + 1)(nodes, p["k"].T, p["heel"].T, p["toe"].T,
                              casadi.repmat(p["model"], 1, n + 1),
                              casadi.repmat(p["torque_max"], 1, n + 1))
    chain = casadi.horzcat(casadi.diagcat(*casadi.horzsplit(blocks, 13)),
                           casadi.MX(casadi.Sparsity(blocks.shape[0] * (n + 1), 4 * n)))
    by_w, by_rows = linear(p["h"])
    return casadi.Function("jac_g", [w, p_all],
                           [nlp(w, p_all)[1], by_w + casadi.mtimes(by_rows, chain)],
                           ["x", "p"], ["g", "jac_g_x"])


def _hessian(n: int, edge_objective: EdgeObjective) -> Any:
    """The Hessian of the program's Lagrangian σ f + λᵀg (upper triangle), node by node.

    Every nonlinear term of :func:`_program` lives at one node: the path
    constraints, the acceleration v̇1 in the trapezoidal rule (weighted by
    −h/2 times the multipliers of the two intervals it joins), the misfit and
    the objective at the edge; the posture's dynamics are linear and the
    jerk's misfit a constant diagonal. So the Hessian is block diagonal: one
    13 × 13 block a node, differentiated once on one node and copied (the same
    matrix casadi's own Hessian of the whole program gives, built in a fraction
    of its time).
    """
    import casadi

    _, node = _node_functions()
    x = casadi.SX.sym("x", 13)
    lam, accel_weight = casadi.SX.sym("lam", _PATH_ROWS), casadi.SX.sym("accel_weight")
    torque_max = casadi.SX.sym("torque_max", len(TORQUE_BOUNDED_JOINTS))
    fit_weight, end_weight = casadi.SX.sym("fit_weight"), casadi.SX.sym("end_weight")
    k_ratio, heel, toe = casadi.SX.sym("K"), casadi.SX.sym("heel"), casadi.SX.sym("toe")
    film, target, tracked = casadi.SX.sym("film", 4), casadi.SX.sym("t"), casadi.SX.sym("tr")
    model = casadi.SX.sym("model", _N_PARAMETERS)
    out = node(x[0:4], x[4:8], x[8:12], x[12], k_ratio, model)
    split = _split(model)
    local = (casadi.dot(lam, _path(out, heel, toe, split["total_mass"] * split["gravity"],
                                   torque_max))
             + accel_weight * out[_A1]
             + fit_weight * _node_misfit(x[0:4], film, out[_F], target, tracked)
             - end_weight * edge_objective(x[12], out[_V2]))
    inputs = [x, lam, accel_weight, fit_weight, end_weight, k_ratio, heel, toe, film, target,
              tracked, model, torque_max]
    block = casadi.Function("node_hessian", inputs, [casadi.triu(casadi.hessian(local, x)[0])],
                            _CSE)

    n_w, n_g = 13 * (n + 1) + 4 * n, _PATH_ROWS * (n + 1) + 13 * n
    w = casadi.MX.sym("x", n_w)
    p_all, p = _parameter_symbol(n)
    lam_f, lam_g = casadi.MX.sym("lam_f"), casadi.MX.sym("lam_g", n_g)
    fit = lam_f * p["w_fit"] / n
    rate = lam_g[_PATH_ROWS * (n + 1) + 12::13]  # the v1 rows' multipliers, one an interval
    zero = casadi.MX.zeros(1, 1)
    joined = casadi.vertcat(zero, rate) + casadi.vertcat(rate, zero)  # the intervals a node joins
    end = casadi.vertcat(casadi.MX.zeros(n, 1), lam_f * p["w_value"])
    ones = casadi.DM.ones(1, n + 1)
    blocks = block.map(n + 1)(
        casadi.reshape(w[:13 * (n + 1)], 13, n + 1),
        casadi.reshape(lam_g[:_PATH_ROWS * (n + 1)], n + 1, _PATH_ROWS).T,
        -p["h"] / 2 * joined.T, fit * ones,
        end.T, p["k"].T, p["heel"].T, p["toe"].T,
        casadi.reshape(p["theta_film"], 4, n + 1), p["force_target"].T, p["tracked"].T,
        casadi.repmat(p["model"], 1, n + 1), casadi.repmat(p["torque_max"], 1, n + 1))
    jerk = casadi.diag(casadi.repmat(2.0 * fit / TYPICAL_JERK_RADPS3**2, 4 * n, 1))
    return casadi.Function("hess_lag", [w, p_all, lam_f, lam_g],
                           [casadi.diagcat(*casadi.horzsplit(blocks, 13), jerk)],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])


def _lift_drag_on_grid(fit: FitResult, time_s: NDArray[np.float64]) -> NDArray[np.float64]:
    """K at each node: its stage's (the stage index from t/T, the last at the edge)."""
    k = fit.problem.lift_drag_ratio
    stage = np.clip(np.floor(time_s / fit.problem.takeoff_duration_s * k.size).astype(int),
                    0, k.size - 1)
    return k[stage]


def _filmed_on_grid(fit: FitResult, time_s: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                               NDArray[np.float64]]:
    """The film alone as an exact jerk-integrated trajectory on the grid.

    A cubic spline through the low-passed film's frames gives θ, θ̇, θ̈ at
    take-off start; the jerk of each interval is fitted by least squares so
    that the integrated posture follows the film at the nodes. It satisfies
    the transcription's dynamics exactly; it is the posture target and the
    first guess of the reconciliation with the plate (:func:`solve_consistent`).
    Returns θ, θ̇, θ̈ at the nodes and the jerk per interval.
    """
    kin = fit.kinematics
    t_film = kin.time_s - fit.takeoff_start_s
    ok = np.all(np.isfinite(kin.posture_rad), axis=1)
    spline = CubicSpline(t_film[ok], kin.posture_rad[ok], axis=0)
    target = spline(time_s)
    theta0, omega0, alpha0 = spline(0.0), spline(0.0, 1), spline(0.0, 2)
    h, n = time_s[1] - time_s[0], time_s.size - 1
    # θ_k = θ0 + t_k ω0 + t_k²/2 α0 + Σ_{i<k} c_{k−i} j_i with the exact triple integrator.
    basis = np.zeros((n + 1, n))
    for k in range(1, n + 1):
        for i in range(k):
            basis[k, i] = _jerk_effect(k - i, h)
    free = theta0 + np.outer(time_s, omega0) + np.outer(time_s**2 / 2.0, alpha0)
    jerk = np.linalg.lstsq(basis[1:], (target - free)[1:], rcond=None)[0]
    theta, omega, alpha = integrate_jerk(theta0, omega0, alpha0, jerk, h)
    return theta, omega, alpha, jerk


def _jerk_effect(steps: int, h: float) -> float:
    """θ at t_k from a unit jerk in interval i, k − i = ``steps`` (exact triple integrator)."""
    # After the interval: θ = h³/6, θ̇ = h²/2, θ̈ = h; then (steps − 1) h of free motion.
    r = (steps - 1) * h
    return h**3 / 6.0 + h**2 / 2.0 * r + h * r * r / 2.0


def integrate_jerk(theta0: NDArray[np.float64], omega0: NDArray[np.float64],
               alpha0: NDArray[np.float64], jerk: NDArray[np.float64], h: float
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """θ, θ̇, θ̈ at the nodes from the start and the jerk per interval (exact).

    The transcription's triple integrator: θ' = θ + h θ̇ + h²/2 θ̈ + h³/6 j, θ̇' = θ̇ + h θ̈ +
    h²/2 j, θ̈' = θ̈ + h j, with the jerk j constant in each interval.

    Parameters
    ----------
    theta0, omega0, alpha0
        θ [rad], θ̇ [rad/s], θ̈ [rad/s²] at the first node, shape ``(4,)``.
    jerk
        The jerk of each interval [rad/s³], shape ``(n, 4)``.
    h
        The interval [s].
    """
    n = jerk.shape[0]
    theta, omega, alpha = (np.empty((n + 1, 4)) for _ in range(3))
    theta[0], omega[0], alpha[0] = theta0, omega0, alpha0
    for k in range(n):
        j = jerk[k]
        theta[k + 1] = theta[k] + h * omega[k] + h * h / 2 * alpha[k] + h**3 / 6 * j
        omega[k + 1] = omega[k] + h * alpha[k] + h * h / 2 * j
        alpha[k + 1] = alpha[k] + h * j
    return theta, omega, alpha


def capacity_margin(required_n: NDArray[np.float64], fitted_n: NDArray[np.float64]) -> float:
    """The constant δ [N] by which F_cap = F_fit(θ3, θ4) + δ is lifted above the fit.

    The smallest lift that makes the force the filmed motion needs (through
    the same model) no larger than the capacity at every node, plus
    :data:`CAPACITY_SLACK_N`; 0 plus the slack where the fit is already above.
    The filmed athlete did push that hard, so the capacity is at least what
    was measured along the filmed path (docs/model.md).

    Parameters
    ----------
    required_n, fitted_n
        F the filmed motion needs and F_fit at its postures [N], shape ``(k,)``.
    """
    return max(0.0, float(np.max(required_n - fitted_n))) + CAPACITY_SLACK_N


def _speed_along(params: NDArray[np.float64], theta: NDArray[np.float64],
                 omega: NDArray[np.float64], alpha: NDArray[np.float64],
                 k_grid: NDArray[np.float64], v1_0: float, h: float) -> NDArray[np.float64]:
    """v1 at the nodes by the implicit trapezoidal rule of the transcription.

    v̇1 = a0 + b v1² at each node ((3.3)/(3.4): drag and lift grow with v1², the
    rest does not depend on it), a0 and b from the node function at v1 = 0 and
    1; each step's quadratic is solved exactly (the root nearest the last speed).
    """
    a0 = _evaluate(params, theta, omega, alpha, np.zeros(theta.shape[0]), k_grid)[:, _A1]
    b = _evaluate(params, theta, omega, alpha, np.ones(theta.shape[0]), k_grid)[:, _A1] - a0
    v1 = np.empty(theta.shape[0])
    v1[0] = v1_0
    for k in range(theta.shape[0] - 1):
        # v' = v + h/2 (a0_k + b_k v² + a0_k' + b_k' v'²), for v' (k' = k + 1).
        known = v1[k] + h / 2.0 * (a0[k] + b[k] * v1[k] ** 2 + a0[k + 1])
        quad = h / 2.0 * b[k + 1]
        if abs(quad) < 1e-15:
            v1[k + 1] = known
        else:  # quad v'² − v' + known = 0, the root that tends to `known` as quad → 0
            v1[k + 1] = 2.0 * known / (1.0 + np.sqrt(1.0 - 4.0 * quad * known))
    return v1


def _evaluate(params: NDArray[np.float64], theta: NDArray[np.float64],
              omega: NDArray[np.float64], alpha: NDArray[np.float64], v1: NDArray[np.float64],
              k_grid: NDArray[np.float64]) -> NDArray[np.float64]:
    """The full node function at every node, shape ``(k, 12)``."""
    _, full = _node_functions()
    k = theta.shape[0]
    values = full.map(k)(theta.T, omega.T, alpha.T, v1[None, :], k_grid[None, :],
                         np.repeat(params[:, None], k, axis=1))
    return np.asarray(values).T


def _motion(params: NDArray[np.float64], time_s: NDArray[np.float64],
            theta: NDArray[np.float64], omega: NDArray[np.float64], alpha: NDArray[np.float64],
            v1: NDArray[np.float64], k_grid: NDArray[np.float64], ankle_y_m: float,
            ankle_x0_m: float, foot: tuple[NDArray[np.float64], NDArray[np.float64]]
            ) -> ConsistentMotion:
    """The record of a motion on the grid, positions in the table frame (``foot``: heel and
    toe from the ankle at each node)."""
    values = _evaluate(params, theta, omega, alpha, v1, k_grid)
    force = values[:, _F]
    skis = v1 - values[:, _VX]  # the skis' speed along the table
    ankle_x = ankle_x0_m + np.concatenate(
        [[0.0], np.cumsum((skis[1:] + skis[:-1]) / 2.0 * np.diff(time_s))])
    with np.errstate(divide="ignore", invalid="ignore"):
        cop = np.where(force > 1.0, values[:, _CX] + values[:, _LEVER] / force, np.nan)
    return ConsistentMotion(
        time_s=time_s, posture_rad=theta, posture_rate_radps=omega,
        com_m=np.stack([ankle_x + values[:, _CX], ankle_y_m + values[:, _CY]], axis=-1),
        com_velocity_mps=np.stack([v1, values[:, _V2]], axis=-1),
        ankle_m=np.stack([ankle_x, np.full_like(ankle_x, ankle_y_m)], axis=-1),
        normal_force_n=force, force_capacity_n=values[:, _CAP],
        cop_x_m=ankle_x + cop, joint_torque_nm=values[:, _TORQUES],
        cop_bounds_x_m=np.stack([ankle_x + foot[0], ankle_x + foot[1]], axis=-1))


def _pack(theta: NDArray[np.float64], omega: NDArray[np.float64], alpha: NDArray[np.float64],
          v1: NDArray[np.float64], jerk: NDArray[np.float64]) -> NDArray[np.float64]:
    """The program's decision vector (column-major nodes, then jerks) from node values."""
    nodes = np.concatenate([theta, omega, alpha, v1[:, None]], axis=1)  # (n+1, 13)
    return np.concatenate([nodes.ravel(), jerk.ravel()])


def _unpack(x: NDArray[np.float64], n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes (n+1, 13) and jerks (n, 4) from the decision vector."""
    return x[:13 * (n + 1)].reshape(n + 1, 13), x[13 * (n + 1):].reshape(n, 4)


def _foot_bounds(values: NDArray[np.float64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Heel and toe [m from the ankle] at each node: :data:`FOOT_ON_SKI_M`, widened to the film.

    Widened only at the nodes where the filmed motion's centre of pressure
    leaves the foot: where the table carries at least a tenth of its largest
    force, to take in that centre of pressure; where it carries less (the
    centre of pressure means little there), to take in its moment within
    :data:`COP_MOMENT_SLACK_NM`; so that the filmed motion is a feasible start.
    """
    force = values[:, _F]
    moment = values[:, _LEVER] + force * values[:, _CX]  # F·p_x about the ankle
    heel = np.full(force.shape, FOOT_ON_SKI_M[0])
    toe = np.full(force.shape, FOOT_ON_SKI_M[1])
    pushing = force > 0.0
    if pushing.any():
        loaded = force > 0.1 * float(np.max(force))
        with np.errstate(divide="ignore", invalid="ignore"):
            cop = np.where(loaded, moment / force, np.nan)
            low = np.where(loaded, cop, (moment + COP_MOMENT_SLACK_NM) / force)
            high = np.where(loaded, cop, (moment - COP_MOMENT_SLACK_NM) / force)
        heel = np.where(pushing, np.minimum(heel, low), heel)
        toe = np.where(pushing, np.maximum(toe, high), toe)
    return heel - 1e-6, toe + 1e-6


def toe_behind_edge(toe_m: float, ankle_x_m: NDArray[np.float64]) -> NDArray[np.float64]:
    """The toe's bound at each node [m ahead of the ankle], kept behind the table's edge.

    The table cannot push beyond its edge, so the centre of pressure stays behind it: at
    node i at most x_edge − x_ankle(t_i) ahead of the ankle, with x_edge the ankle's position
    when the take-off ends (the last node: the skis leave the table there, the sample
    generator's convention; beyond the paper, docs/model.md).

    Parameters
    ----------
    toe_m
        The foot's toe [m ahead of the ankle] (:data:`FOOT_ON_SKI_M`).
    ankle_x_m
        The filmed ankle along the table at the nodes [m]: the optimum's ankle travels the
        filmed distance to within its change of speed (0.2 % on the samples, under a
        millimetre over the last nodes).
    """
    return np.minimum(toe_m, ankle_x_m[-1] - ankle_x_m)


def _near_film(x: NDArray[np.float64], n: int, theta_film: NDArray[np.float64]) -> bool:
    """Whether a reconciled trajectory's posture stays within the film's noise.

    Within :data:`BALANCED_POSTURE_RMS_DEG` RMS of the film (the nodes' θ): a balanced
    trajectory further off is not the filmed motion but another one.
    """
    nodes, _ = _unpack(x, n)
    posture_rms = float(np.degrees(np.sqrt(np.mean((nodes[:, 0:4] - theta_film) ** 2))))
    return posture_rms <= BALANCED_POSTURE_RMS_DEG


def _measured_on_grid(time_s: NDArray[np.float64], sample_time_s: NDArray[np.float64],
                      force_n: NDArray[np.float64]) -> NDArray[np.float64]:
    """The plate's force at the nodes (NaN samples skipped; NaN where none is finite)."""
    ok = np.isfinite(force_n)
    if not ok.any():
        return np.full(time_s.shape, np.nan)
    return np.interp(time_s, sample_time_s[ok], force_n[ok])


@dataclass(frozen=True)
class _Solve:
    """One run of the program: its end, IPOPT's status, its worst violation, its objective,
    and IPOPT's multipliers of the bounds and constraints there."""

    x: NDArray[np.float64]
    status: str
    violation: float
    value: float
    lam_x: NDArray[np.float64]
    lam_g: NDArray[np.float64]


#: IPOPT's options of a warm start (beyond :data:`_IPOPT`, whose tolerance holds): start from
#: the given point and multipliers, hardly pushed into the bounds' interior, with a small
#: barrier parameter that IPOPT adapts (on 8 of the sample's draws about 9 iterations to
#: reconcile and 23 to the optimum, against some 30 a start from scratch; a monotone
#: barrier from 1e-3 or 1e-5 took 28-29; bench/README.md, "uncertainty").
_WARM_IPOPT: dict[str, Any] = {
    "warm_start_init_point": "yes", "mu_strategy": "adaptive", "mu_init": 1e-4,
    "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6,
    "warm_start_slack_bound_push": 1e-6, "warm_start_bound_frac": 1e-6,
    "warm_start_slack_bound_frac": 1e-6}


@functools.cache
def _warm_solver(n: int, edge_objective: EdgeObjective) -> Any:
    """The program of :func:`_program` under IPOPT's warm-start options (:data:`_WARM_IPOPT`).

    The same problem, the same derivatives: the compiled program's own oracle, its
    gradient, its constraint Jacobian and its Hessian of the Lagrangian, taken from
    its solver; only IPOPT's options differ (casadi fixes them when a solver is made).
    """
    import casadi

    solver = _program(n, edge_objective).solver
    return casadi.nlpsol(
        "consistent_warm", "ipopt", solver.oracle(),
        {**_IPOPT, "hess_lag": solver.get_function("nlp_hess_l"),
         "jac_g": solver.get_function("nlp_jac_g"), "grad_f": solver.get_function("nlp_grad_f"),
         "ipopt": {**_IPOPT["ipopt"], **_WARM_IPOPT}})


def _run(program: _Program, x0: NDArray[np.float64], params: NDArray[np.float64],
         lbx: NDArray[np.float64], ubx: NDArray[np.float64], lbg: NDArray[np.float64],
         ubg: NDArray[np.float64], *,
         warm: tuple[Any, NDArray[np.float64], NDArray[np.float64]] | None = None) -> _Solve:
    """One IPOPT run from ``x0``; with ``warm`` (the warm solver, the multipliers of the bounds
    and of the constraints to start from) a warm start."""
    if warm is None:
        solver = program.solver
        result = solver(x0=x0, p=params, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    else:
        solver, lam_x0, lam_g0 = warm
        result = solver(x0=x0, p=params, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, lam_x0=lam_x0,
                        lam_g0=lam_g0)
    x = np.asarray(result["x"]).ravel()
    g_val = np.asarray(result["g"]).ravel()
    violation = float(max(np.max(lbg - g_val), np.max(g_val - ubg), 0.0))
    return _Solve(x=x, status=str(solver.stats()["return_status"]),
                  violation=violation, value=float(program.value(x, params)),
                  lam_x=np.asarray(result["lam_x"]).ravel(),
                  lam_g=np.asarray(result["lam_g"]).ravel())


def _same_end(a: _Solve, b: _Solve, n: int) -> bool:
    """Whether two feasible ends are the same point (:data:`AGREE_OBJECTIVE`, posture)."""
    if abs(a.value - b.value) > AGREE_OBJECTIVE * max(1.0, abs(a.value)):
        return False
    posture_a, posture_b = _unpack(a.x, n)[0][:, 0:4], _unpack(b.x, n)[0][:, 0:4]
    return float(np.max(np.abs(posture_a - posture_b))) <= AGREE_POSTURE_RAD


def filmed_torque_bounds_nm(filmed_torque_nm: NDArray[np.float64]) -> NDArray[np.float64]:
    """The optimum's torque bound at each joint of :data:`TORQUE_BOUNDED_JOINTS` [N·m]:
    :data:`TORQUE_FACTOR` × the filmed motion's peak |τ| there, plus
    :data:`TORQUE_SLACK_NM` (beyond the paper; docs/model.md).

    Parameters
    ----------
    filmed_torque_nm
        The filmed motion's joint torques through the model [N·m], shape ``(k, 4)``,
        ankle..neck (inverse dynamics, :class:`~skijump.core.records.ConsistentMotion`).
    """
    peak = np.nanmax(np.abs(filmed_torque_nm[:, list(TORQUE_BOUNDED_JOINTS)]), axis=0)
    return TORQUE_FACTOR * peak + TORQUE_SLACK_NM


def _program_values(n: int, **parts: Any) -> NDArray[np.float64]:
    return np.concatenate([np.asarray(parts[name], dtype=np.float64).ravel()
                           for name, _ in _program_parameters(n)])


def solve_consistent(fit: FitResult, paper: StagedSolution | None = None, *,
                     objective: Objective = Objective.SPEED,
                     edge_objective: EdgeObjective | None = None,
                     warm: ConsistentSolution | None = None) -> ConsistentSolution:
    """The consistent optimum of the take-off (module docstring; docs/model.md).

    Parameters
    ----------
    fit
        The fitted session: kinematics and force (the filmed motion), segments,
        F(θ3, θ4), and the problem (T, v⁰, masses, air, friction, K per stage,
        force domain).
    paper
        The staged optimum, whose final posture seeds the "paper-law" start;
        ``None`` skips that start.
    objective
        What is maximised at the edge.
    edge_objective
        The objective's function of (v1, v2) at the edge, for an objective that
        :data:`OBJECTIVES` does not hold ("distance": pipeline passes the
        flight stage's); by default ``OBJECTIVES[objective]``.
    warm
        A consistent solution of a nearby session (the uncertainty's nominal, of
        which ``fit`` is a draw): film and plate are reconciled from its filmed
        motion, and the optimum is sought from its optimum alone (the start
        :data:`WARM_START`), the multi-start over :data:`STARTS` only where that
        start ends infeasible or unsolved (where ``warm`` kept no ``warm_start``, or no
        start of it beat its filmed motion, the multi-start alone). The answer is then
        the local optimum reached from the nominal's, which need not be the one the
        multi-start would pick.

    Returns
    -------
    ConsistentSolution
        The best local optimum over the starts run (the filmed motion when none
        beats it), the filmed motion through the same model, every start.

    Raises
    ------
    OptimizeError
        When the objective has no function, the film does not cover the take-off,
        or the numbers break the solver (casadi's or numpy's error, named).
    """
    try:
        return _solve(fit, paper, objective=objective, edge_objective=edge_objective, warm=warm)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as error:
        raise OptimizeError(f"expected a solvable consistent model, found {type(error).__name__}:"
                            f" {str(error).strip().splitlines()[-1] if str(error).strip() else ''}",
                            location="consistent model") from error


def _solve(fit: FitResult, paper: StagedSolution | None, *, objective: Objective,
           edge_objective: EdgeObjective | None,
           warm: ConsistentSolution | None = None) -> ConsistentSolution:
    """:func:`solve_consistent` without its translation of the solver's errors."""
    chosen = edge_objective if edge_objective is not None else OBJECTIVES.get(objective)
    if chosen is None:
        raise OptimizeError(f"expected a function for the objective '{objective.value}' "
                            "(the flight stage's), found none", location="optimize.objective")
    problem, kin = fit.problem, fit.kinematics
    t_film = kin.time_s - fit.takeoff_start_s
    if t_film[0] > 0.0 or t_film[-1] < problem.takeoff_duration_s:
        raise OptimizeError("expected film frames over the whole take-off for the consistent "
                            f"model, found {kin.time_s[0]:.4f}..{kin.time_s[-1]:.4f} s",
                            location="film")
    n = GRID_INTERVALS
    time_s = np.linspace(0.0, problem.takeoff_duration_s, n + 1)
    h = float(time_s[1])
    k_grid = _lift_drag_on_grid(fit, time_s)
    on_table = (t_film >= 0.0) & (t_film <= problem.takeoff_duration_s)
    ankle = kin.position_m[on_table, LANDMARKS.index("ankle"), :]
    ankle_y = float(np.nanmean(ankle[:, 1]))
    ankle_x0 = float(np.interp(0.0, t_film[on_table], ankle[:, 0]))
    v1_0 = float(problem.initial_velocity_mps[0])
    program = _program(n, chosen)
    n_x = 13 * (n + 1) + 4 * n
    n_path = program.n_path

    # 1. The filmed motion through the model: film and plate reconciled.
    plain = _parameter_values(fit, 0.0, -ankle_y)
    theta_r, omega_r, alpha_r, jerk_r = _filmed_on_grid(fit, time_s)
    measured = _measured_on_grid(time_s, t_film, kin.force_n)
    target = measured.copy()
    target[0] = target[n] = np.nan  # the plate steps between film frames: the ends are free
    tracked = np.isfinite(target)
    v1_r = _speed_along(plain, theta_r, omega_r, alpha_r, k_grid, v1_0, h)
    lbx, ubx = np.full(n_x, -np.inf), np.full(n_x, np.inf)
    lbx[12] = ubx[12] = v1_0
    ubg = np.concatenate([np.full(_PATH_ROWS * n_path, np.inf), np.zeros(program.n_dynamics)])
    free_torques = np.full(2 * len(TORQUE_BOUNDED_JOINTS) * n_path, -np.inf)
    common = {"k": k_grid, "h": h, "theta_film": theta_r,
              "force_target": np.where(tracked, target, 0.0), "tracked": tracked,
              "torque_max": np.zeros(len(TORQUE_BOUNDED_JOINTS))}  # free while reconciling
    start_r = _pack(theta_r, omega_r, alpha_r, v1_r, jerk_r)
    kept = None if warm is None else warm.warm_start
    from_warm = None  # the reconciliation warm-started from the nominal's
    if kept is not None and kept.reconciled_x.shape == start_r.shape:
        start_r = np.asarray(kept.reconciled_x)
        from_warm = (_warm_solver(n, chosen), kept.reconciled_lam_x, kept.reconciled_lam_g)
    # First with the centre of pressure under the foot (the filmed body was balanced) ...
    on_foot = {"heel": np.full(n + 1, FOOT_ON_SKI_M[0]),
               "toe": toe_behind_edge(FOOT_ON_SKI_M[1],
                                      np.interp(time_s, t_film[on_table], ankle[:, 0]))}
    balanced_rows = np.concatenate([np.zeros(n_path), np.full(n_path, -np.inf),
                                    np.zeros(2 * n_path), free_torques,
                                    np.zeros(program.n_dynamics)])
    reconciled = _run(program, start_r,
                      _program_values(n, model=plain, w_fit=1.0, w_value=0.0, **common,
                                      **on_foot),
                      lbx, ubx, balanced_rows, ubg, warm=from_warm)
    within_foot = (reconciled.status in _SOLVED and reconciled.violation < FEASIBILITY_TOL
                   and _near_film(reconciled.x, n, theta_r))
    if not within_foot:  # ... else (no balanced motion near film and plate) without it
        logger.warning("consistent model: no motion near the film and the plate keeps the "
                       "centre of pressure under the foot (%s); the foot is widened to the "
                       "film's", reconciled.status)
        relaxed = np.concatenate([np.zeros(n_path), np.full(3 * n_path, -np.inf), free_torques,
                                  np.zeros(program.n_dynamics)])
        reconciled = _run(program, start_r,
                          _program_values(n, model=plain, w_fit=1.0, w_value=0.0, **common,
                                          heel=np.zeros(n + 1), toe=np.zeros(n + 1)),
                          lbx, ubx, relaxed, ubg, warm=from_warm)
    nodes, jerk_f = _unpack(reconciled.x, n)
    theta_f, omega_f, alpha_f = integrate_jerk(nodes[0, 0:4], nodes[0, 4:8], nodes[0, 8:12],
                                           jerk_f, h)
    v1_f = _speed_along(plain, theta_f, omega_f, alpha_f, k_grid, v1_0, h)
    values_f = _evaluate(plain, theta_f, omega_f, alpha_f, v1_f, k_grid)
    margin = capacity_margin(values_f[:, _F], values_f[:, _CAP])
    params = _parameter_values(fit, margin, -ankle_y)
    if within_foot:  # the filmed motion keeps the foot (within ε): no widening
        heel, toe = on_foot["heel"], on_foot["toe"]
    else:
        heel, toe = _foot_bounds(values_f)
    filmed = _motion(params, time_s, theta_f, omega_f, alpha_f, v1_f, k_grid, ankle_y, ankle_x0,
                     (heel, toe))

    # 2. Bounds, each widened to take in the filmed motion (so that it is a feasible start).
    low = np.radians([ANATOMICAL_RANGE_DEG[k][0] for k in POSTURE_KEYS])
    high = np.radians([ANATOMICAL_RANGE_DEG[k][1] for k in POSTURE_KEYS])
    if problem.posture_limits_rad is not None:
        low = np.maximum(low, problem.posture_limits_rad[0])
        high = np.minimum(high, problem.posture_limits_rad[1])
    low = np.minimum(low, theta_f.min(axis=0) - 1e-9)
    high = np.maximum(high, theta_f.max(axis=0) + 1e-9)
    rate_max = np.maximum(RATE_FACTOR * np.abs(omega_f).max(axis=0), RATE_FLOOR[0])
    acc_max = np.maximum(RATE_FACTOR * np.abs(alpha_f).max(axis=0), RATE_FLOOR[1])
    jerk_max = np.maximum(RATE_FACTOR * np.abs(jerk_f).max(axis=0), RATE_FLOOR[2])
    node_low = np.concatenate([low, -rate_max, -acc_max, [0.0]])
    node_high = np.concatenate([high, rate_max, acc_max, [np.inf]])
    lbx = np.concatenate([np.tile(node_low, n + 1), np.tile(-jerk_max, n)])
    ubx = np.concatenate([np.tile(node_high, n + 1), np.tile(jerk_max, n)])
    lbx[:8] = ubx[:8] = np.concatenate([theta_f[0], omega_f[0]])  # the filmed start
    lbx[12] = ubx[12] = v1_0
    lbg = np.zeros(_PATH_ROWS * n_path + program.n_dynamics)
    torque_max = filmed_torque_bounds_nm(filmed.joint_torque_nm)
    solve_params = _program_values(n, model=params, w_fit=0.0, w_value=1.0,
                                   **{**common, "heel": heel, "toe": toe,
                                      "torque_max": torque_max})

    # 3. The starts.
    starts_x = {"filmed": _pack(theta_f, omega_f, alpha_f, v1_f, jerk_f)}
    faster = CubicSpline(time_s, theta_f, axis=0)(np.minimum(time_s * 1.15, time_s[-1]))
    starts_x["filmed-faster"] = _pack(faster, omega_f, alpha_f, v1_f, jerk_f)
    if paper is not None:
        law = posture_at(time_s, theta_f[0], paper.posture_rad[-1], problem.takeoff_duration_s)
        starts_x["paper-law"] = _pack(law, omega_f, alpha_f, v1_f, jerk_f)
    filmed_value = float(program.value(starts_x["filmed"], solve_params))
    tried: list[ConsistentStart] = []
    best_x, best_value, improved = starts_x["filmed"], filmed_value, False
    best: _Solve | None = None
    ends: list[_Solve] = []
    names: tuple[str, ...] = STARTS
    if kept is not None and kept.optimum_x is not None and kept.optimum_lam_x is not None \
            and kept.optimum_lam_g is not None and kept.optimum_x.shape == start_r.shape:
        run = _run(program, np.asarray(kept.optimum_x), solve_params, lbx, ubx, lbg, ubg,
                   warm=(_warm_solver(n, chosen), kept.optimum_lam_x, kept.optimum_lam_g))
        tried.append(ConsistentStart(name=WARM_START, status=run.status, objective=run.value,
                                     max_violation=run.violation))
        logger.info("consistent start %s: %s, objective %.4f, violation %.1e", WARM_START,
                    run.status, run.value, run.violation)
        if run.status in _SOLVED and run.violation < FEASIBILITY_TOL:
            names = ()  # the warm start reached a local optimum: the multi-start is not run
            if run.value > best_value:
                best_x, best_value, improved, best = run.x, run.value, True, run
    for name in names:
        if name not in starts_x:
            continue
        if any(_same_end(a, b, n) for i, a in enumerate(ends) for b in ends[:i]):
            tried.append(ConsistentStart(name=name, status=SKIPPED, objective=float("nan"),
                                         max_violation=float("nan")))
            continue
        run = _run(program, starts_x[name], solve_params, lbx, ubx, lbg, ubg)
        tried.append(ConsistentStart(name=name, status=run.status, objective=run.value,
                                     max_violation=run.violation))
        logger.info("consistent start %s: %s, objective %.4f, violation %.1e", name,
                    run.status, run.value, run.violation)
        if run.violation < FEASIBILITY_TOL:
            ends.append(run)
            if run.value > best_value:
                best_x, best_value, improved, best = run.x, run.value, True, run
    nodes, jerk_best = _unpack(best_x, n)
    theta, omega, alpha = integrate_jerk(nodes[0, 0:4], nodes[0, 4:8], nodes[0, 8:12], jerk_best, h)
    v1 = _speed_along(params, theta, omega, alpha, k_grid, v1_0, h)
    optimum = _motion(params, time_s, theta, omega, alpha, v1, k_grid, ankle_y, ankle_x0,
                      (heel, toe))
    return ConsistentSolution(
        optimum=optimum, filmed=filmed, objective=objective,
        objective_value=best_value, filmed_objective_value=filmed_value,
        starts=tuple(tried), improved=improved, reconcile_status=reconciled.status,
        capacity_margin_n=margin, cop_bounds_m=(float(heel.min()), float(toe.max())),
        filmed_within_foot=within_foot, torque_bounds_nm=torque_max,
        posture_bounds_rad=np.stack([low, high]), rate_bounds_radps=rate_max,
        warm_start=ConsistentWarmStart(
            reconciled_x=reconciled.x, reconciled_lam_x=reconciled.lam_x,
            reconciled_lam_g=reconciled.lam_g,
            optimum_x=None if best is None else best.x,
            optimum_lam_x=None if best is None else best.lam_x,
            optimum_lam_g=None if best is None else best.lam_g))
