"""The consistent model's node function against the body chain of core.body (no solve).

The program uses the chain's mass-weighted sums (``mass_weighted_chain``); here the
centre of mass and the angular momentum are recomputed from the segments' own
centres of mass (``segment_com_positions``) and differentiated numerically.
"""

from __future__ import annotations

import numpy as np
import pytest

import skijump.optimize.consistent as consistent
from skijump.core.body import SegmentParameters, segment_com_positions, system_com
from skijump.core.records import ForceCoefficients, TakeoffProblem
from skijump.core.settings import Objective
from skijump.optimize.model import ANGLE_RATES

SEGMENTS = SegmentParameters(
    mass_kg=np.array([4.0, 6.5, 14.0, 30.0, 5.0, 3.5, 2.5]),
    length_m=np.array([1.6, 0.45, 0.47, 0.52, 0.26, 0.31, 0.27]),
    com_fraction=np.array([0.5, 0.42, 0.43, 0.55, 0.5, 0.44, 0.47]),
    inertia_kgm2=np.array([0.9, 0.1, 0.25, 1.4, 0.03, 0.02, 0.01]),
    arm_offset_rad=np.radians([200.0, 170.0]),
    ski_com_m=np.array([0.12, -0.04]))
INERTIA = np.array([0.1, 0.25, 1.4, 0.03, 0.02, 0.01])
MU, SURFACE_Y = 0.05, -0.09


class _Fit:
    """What ``_parameter_values`` reads of a fit: the problem and the segments."""

    segments = SEGMENTS
    problem = TakeoffProblem(
        total_mass_kg=float(SEGMENTS.mass_kg.sum()), inertia_kgm2=INERTIA,
        frontal_area_m2=np.array([0.05, 0.08, 0.3, 0.04]),
        force=ForceCoefficients(-300.0, 800.0, -200.0, 500.0, 100.0, 700.0),
        takeoff_duration_s=0.2, lift_drag_ratio=np.zeros(9),
        initial_velocity_mps=np.array([20.0, 0.0]),
        initial_posture_rad=np.radians([60.0, 120.0, 100.0, 150.0]),
        final_posture_rad=np.radians([90.0, 170.0, 150.0, 170.0]), friction_coefficient=MU,
        segments=SEGMENTS)


def _numeric(theta0, omega0, alpha0, step=1e-4):
    """c, ċ, c̈ and H, Ḣ about the centre of mass along θ(t) = θ0 + ω0 t + α0 t²/2 at t = 0."""
    def at(t):
        theta = theta0 + omega0 * t + alpha0 * t * t / 2.0
        rho = segment_com_positions(theta, SEGMENTS)
        return rho, system_com(rho, SEGMENTS.mass_kg), omega0 + alpha0 * t

    def momentum(t):
        (r0, c0, _), (r1, c1, _) = at(t - step), at(t + step)
        rho, com, omega = at(t)
        rel, rel_rate = rho - com, (r1 - r0 - (c1 - c0)) / (2 * step)
        cross = rel[:, 0] * rel_rate[:, 1] - rel[:, 1] * rel_rate[:, 0]
        return INERTIA @ (ANGLE_RATES @ omega) + SEGMENTS.mass_kg @ cross

    coms = [at(t)[1] for t in (-step, 0.0, step)]
    rate = (coms[2] - coms[0]) / (2 * step)
    acc = (coms[2] - 2 * coms[1] + coms[0]) / step**2
    return coms[1], rate, acc, momentum(0.0), (momentum(step) - momentum(-step)) / (2 * step)


def _random_node(seed: int, *, full: bool):
    """A random state (θ, θ̇, θ̈) near a take-off posture and the node function's outputs
    there, no air (v1 = 0, K = 0); ``full`` with the joint torques."""
    rng = np.random.default_rng(seed)
    theta = np.radians([60.0, 120.0, 100.0, 150.0]) + rng.normal(0.0, 0.3, 4)
    omega, alpha = rng.normal(0.0, 4.0, 4), rng.normal(0.0, 40.0, 4)
    node = consistent._node_functions()[1 if full else 0]
    params = consistent._parameter_values(_Fit(), 0.0, SURFACE_Y)  # type: ignore[arg-type]
    return theta, omega, alpha, np.asarray(node(theta, omega, alpha, 0.0, 0.0, params)).ravel()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_node_function_is_the_chain_s_centre_of_mass_and_angular_momentum(seed):
    theta, omega, alpha, out = _random_node(seed, full=False)
    com, rate, acc, _, momentum_rate = _numeric(theta, omega, alpha)
    assert out[consistent._CX] == pytest.approx(com[0], abs=1e-12)
    assert out[consistent._CY] == pytest.approx(com[1], abs=1e-12)
    assert out[consistent._VX] == pytest.approx(rate[0], rel=1e-6)
    assert out[consistent._V2] == pytest.approx(rate[1], rel=1e-6)
    force = out[consistent._F]
    mass = SEGMENTS.mass_kg.sum()
    assert force == pytest.approx(mass * (acc[1] + 9.8), rel=1e-5)  # Newton, ⊥ the table
    # The table's moment: Ḣ = F (p_x − c_x) + μ F (p_y − c_y), the node's lever is F (p_x − c_x).
    lever = momentum_rate - MU * force * (SURFACE_Y - com[1])
    assert out[consistent._LEVER] == pytest.approx(lever, rel=1e-5, abs=1e-6)


def test_the_mass_weighted_chain_regroups_the_chain_s_sums():
    from skijump.core.body import chain_weights

    com_weights, com_skis, q = consistent.mass_weighted_chain(
        chain_weights(SEGMENTS), SEGMENTS.mass_kg, SEGMENTS.ski_com_m)
    assert com_skis == pytest.approx(SEGMENTS.mass_kg[0] * SEGMENTS.ski_com_m
                                     / SEGMENTS.mass_kg.sum())
    np.testing.assert_allclose(q, q.T, atol=1e-12)  # Q is symmetric ...
    assert np.all(np.linalg.eigvalsh(q) > -1e-9)  # ... and a mass-weighted covariance
    theta = np.radians([70.0, 130.0, 90.0, 160.0])
    phi = ANGLE_RATES @ theta + np.concatenate([[0.0, np.pi, 0.0, np.pi],
                                                SEGMENTS.arm_offset_rad])
    com = com_skis + com_weights @ np.column_stack([np.cos(phi), np.sin(phi)])
    expected = system_com(segment_com_positions(theta, SEGMENTS), SEGMENTS.mass_kg)
    np.testing.assert_allclose(com, expected, atol=1e-12)


def _program_point(n: int, rng: np.random.Generator):
    """A point of the n-interval program: (x, parameters for (w_fit, w_value)) at random."""
    nodes = np.tile(np.concatenate([np.radians([60.0, 120.0, 100.0, 150.0]), np.zeros(8),
                                    [20.0]]), (n + 1, 1))
    nodes[:, :12] += rng.normal(0.0, 0.3, (n + 1, 12))
    x = np.concatenate([nodes.ravel(), rng.normal(0.0, 100.0, 4 * n)])
    model = consistent._parameter_values(_Fit(), 30.0, SURFACE_Y)  # type: ignore[arg-type]

    def params(w_fit: float, w_value: float) -> np.ndarray:
        return consistent._program_values(
            n, model=model, k=rng.uniform(0.0, 1.0, n + 1), h=0.05,
            heel=np.full(n + 1, -0.1), toe=np.full(n + 1, 0.2),
            theta_film=rng.normal(2.0, 0.3, 4 * (n + 1)),
            force_target=rng.normal(900.0, 50.0, n + 1), tracked=[0, 1, 1, 1, 0],
            w_fit=w_fit, w_value=w_value, torque_max=[300.0, 350.0, 400.0])
    return x, params


def test_the_program_s_hessian_built_node_by_node_is_casadi_s_own():
    import casadi

    n = 4
    program = consistent._program(n, consistent.OBJECTIVES[Objective.SPEED])
    rng = np.random.default_rng(3)
    x, parameters = _program_point(n, rng)
    for w_fit, w_value in ((1.0, 0.0), (0.0, 1.0)):
        params = parameters(w_fit, w_value)
        lam_f, lam_g = 0.7, rng.normal(0.0, 1.0, consistent._PATH_ROWS * (n + 1) + 13 * n)
        w = casadi.SX.sym("w", x.size)
        own = casadi.Function("own", [w], [casadi.hessian(
            program.lagrangian.expand()(w, params, lam_f, lam_g), w)[0]])
        built = program.solver.get_function("nlp_hess_l")(x, params, lam_f, lam_g)
        expected = np.asarray(own(x))
        np.testing.assert_allclose(np.asarray(casadi.DM(built).full()),
                                   np.triu(expected), rtol=1e-9, atol=1e-9 * np.abs(
                                       expected).max())


@pytest.mark.parametrize("seed", [0, 1])
def test_the_node_function_s_joint_torques_are_the_chain_s_inverse_dynamics(seed):
    """τ_J = Σ_distal [I φ̈ + m (ρ − P_J) × (a − g)], body by body from core.body's centres
    and joints (accelerations by central differences), against the regrouped sums the
    program uses (``joint_torque_sums``)."""
    from skijump.core.body import joint_positions

    theta, omega, alpha, out = _random_node(seed, full=True)
    step = 1e-4

    def bodies(t):
        return segment_com_positions(theta + omega * t + alpha * t * t / 2.0, SEGMENTS)

    acc = (bodies(step) - 2.0 * bodies(0.0) + bodies(-step)) / step**2
    # No air: the skis (and ankle) slide at a1 = −μ F / m + g sin α along the table (α = 0
    # here), relative to which the chain moves; gravity is −g across the table.
    com_acc = (system_com(bodies(step), SEGMENTS.mass_kg)
               - 2.0 * system_com(bodies(0.0), SEGMENTS.mass_kg)
               + system_com(bodies(-step), SEGMENTS.mass_kg)) / step**2
    ankle_acc = np.array([out[consistent._A1] - com_acc[0], 0.0])
    gravity = np.array([0.0, -9.8])
    spin_rate = ANGLE_RATES @ alpha
    joints = joint_positions(theta, SEGMENTS)
    rho = bodies(0.0)
    for j, (distal, point) in enumerate(zip(consistent.DISTAL_BODIES, consistent.JOINT_POINTS,
                                            strict=True)):
        at = np.zeros(2) if not point else joints[point]
        tau = 0.0
        for b in distal:
            arm, net = rho[b] - at, SEGMENTS.mass_kg[b] * (acc[b] + ankle_acc - gravity)
            tau += INERTIA[b - 1] * spin_rate[b - 1] + arm[0] * net[1] - arm[1] * net[0]
        assert out[consistent._TORQUES][j] == pytest.approx(tau, rel=1e-5, abs=1e-4), j


def test_the_program_s_jacobian_built_node_by_node_is_casadi_s_own():
    import casadi

    n = 4
    program = consistent._program(n, consistent.OBJECTIVES[Objective.SPEED])
    x, parameters = _program_point(n, np.random.default_rng(5))
    params = parameters(1.0, 0.0)
    # The constraints are the Lagrangian's gradient in its multipliers.
    n_g = consistent._PATH_ROWS * (n + 1) + 13 * n
    w, lam = casadi.SX.sym("w", x.size), casadi.SX.sym("lam", n_g)
    g = casadi.gradient(program.lagrangian.expand()(w, params, 0.0, lam), lam)
    own = casadi.Function("own", [w, lam], [g, casadi.jacobian(g, w)])
    g_own, jac_own = (np.asarray(casadi.DM(v).full()) for v in own(x, np.zeros(n_g)))
    g_built, jac_built = (np.asarray(casadi.DM(v).full())
                          for v in program.solver.get_function("nlp_jac_g")(x, params))
    np.testing.assert_allclose(g_built, g_own, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(jac_built, jac_own, rtol=1e-9,
                               atol=1e-9 * np.abs(jac_own).max())
    assert np.abs(jac_own).max() > 1.0  # the path rows and the dynamics are in it


def test_the_toe_is_kept_behind_the_table_s_edge():
    ankle = np.array([-0.5, -0.3, -0.15, -0.04])  # the ankle reaches the edge's x, -0.04 m
    np.testing.assert_allclose(consistent.toe_behind_edge(0.2, ankle), [0.2, 0.2, 0.11, 0.0])
