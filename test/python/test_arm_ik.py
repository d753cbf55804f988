# SPDX-License-Identifier: BSD-3-Clause
"""Newton-Raphson IK (alandr.arm.ik) on the UR3 model."""
import doctest
import math

import numpy as np
import pytest

from alandr.arm import ik as ik_module
from alandr.arm.ik import IKParams, IKSolver, ik_newton
from alandr.arm.kinematics import log_rotation
from alandr.arm.ur3 import load_ur3

UR3 = load_ur3()


def _errors(T, T_d):
    return np.linalg.norm(T[:3, 3] - T_d[:3, 3]), np.linalg.norm(log_rotation(T[:3, :3].T @ T_d[:3, :3]))


def test_docstring_examples():
    failures, tried = doctest.testmod(ik_module)
    assert tried > 0 and failures == 0


def test_random_reachable_poses_converge():
    """1000 poses = FK of random configurations within the limits, each solved from another random configuration."""
    solver = IKSolver(UR3, IKParams(random_seed=11))
    rng = np.random.default_rng(12)
    lower, upper = np.array(UR3.limits.lower), np.array(UR3.limits.upper)
    n, converged, worst_p, worst_w, failures = 1000, 0, 0.0, 0.0, []
    for _ in range(n):
        T_d = UR3.fk(rng.uniform(lower, upper))
        result = solver.solve(T_d, rng.uniform(lower, upper))
        if not result.success:
            failures.append(result.reason)
            continue
        converged += 1
        err_p, err_w = _errors(UR3.fk(result.q), T_d)
        assert err_p == pytest.approx(result.position_error_m, abs=1e-9)
        assert UR3.limits.within(result.q), f'solution {result.q} outside the joint limits'
        worst_p, worst_w = max(worst_p, err_p), max(worst_w, err_w)
    assert converged / n >= 0.995, f'{converged}/{n} converged; failures: {failures[:5]}'
    assert worst_p <= 1e-3 and worst_w <= 0.01, f'worst errors {worst_p} m, {worst_w} rad'


def test_solution_from_a_nearby_seed_stays_on_its_branch():
    rng = np.random.default_rng(5)
    solver = IKSolver(UR3)
    for _ in range(50):
        q = rng.uniform(np.array(UR3.limits.lower) + 0.3, np.array(UR3.limits.upper) - 0.3)
        result = solver.solve(UR3.fk(q), q + rng.normal(0, 0.05, 6))
        assert result.success, result.reason
        assert np.max(np.abs(result.q - q)) < 1e-2, f'{result.q} vs {q}'


def test_unreachable_poses_are_reported_not_solved():
    solver = IKSolver(UR3)
    beyond = np.eye(4)
    beyond[:3, 3] = (0.8, 0.1, 0.1)
    result = solver.solve(beyond, UR3.home)
    assert not result.success and result.reason.startswith('out of reach') and result.iterations == 0
    # inside the reach sphere but impossible: cup pointing down on the base axis (the wrist offset forbids it)
    down_on_axis = np.eye(4)
    down_on_axis[:3, :3] = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]     # tool x axis = -z
    down_on_axis[:3, 3] = (0.0, 0.0, 0.25)
    result = solver.solve(down_on_axis, UR3.home)
    assert not result.success and result.reason.startswith('no convergence')
    err_p, err_w = _errors(UR3.fk(result.q), down_on_axis)
    assert err_p == pytest.approx(result.position_error_m, abs=1e-9)
    assert err_p > IKParams().position_tolerance_m or err_w > IKParams().orientation_tolerance_rad
    assert result.attempts == IKParams().max_attempts


def test_max_iterations_is_honoured():
    T_d = UR3.fk([1.0, -0.5, 1.5, 0.5, -1.0, 2.0])
    params = IKParams(max_attempts=1)
    result = IKSolver(UR3, params).solve(T_d, UR3.home, max_iterations=2)
    assert result.iterations <= 2
    result = ik_newton(UR3, T_d, UR3.home, max_iterations=100, params=params)
    assert result.success and result.iterations <= 100


def test_singular_targets_converge():
    """Wrist (q5 = 0), elbow (q3 = 0) and shoulder singularities: damped least squares still gets there."""
    solver = IKSolver(UR3)
    for q in ([0.3, -0.6, 1.1, -0.4, 0.0, 0.2], [0.3, -0.6, 0.0, -0.4, 0.7, 0.2], [0, 0, 0, 0, 0, 0],
              [0.5, 0.2, 0.0, 0.0, 0.0, 0.0]):
        T_d = UR3.fk(q)
        result = solver.solve(T_d, np.array(q) + 0.3)
        assert result.success, result.reason
        err_p, err_w = _errors(UR3.fk(result.q), T_d)
        assert err_p <= 1e-3 and err_w <= 0.01


def test_undamped_newton_from_a_singular_seed():
    """damping 0 (pure Newton) is allowed: seeded exactly at a singular configuration, J J^T cannot be inverted and
    the step is the pseudo-inverse's instead (it raised numpy's LinAlgError before)."""
    solver = IKSolver(UR3, IKParams(damping=0.0))
    for q in ([0, 0, 0, 0, 0, 0], [0.3, -0.6, 1.1, -0.4, 0.0, 0.2], [0.5, 0.2, 0.0, 0.0, 0.0, 0.0]):
        T_d = UR3.fk(q)
        result = solver.solve(T_d, np.array(q))
        assert result.success, result.reason
        err_p, err_w = _errors(UR3.fk(result.q), T_d)
        assert err_p <= 1e-3 and err_w <= 0.01
        T_d = UR3.fk(np.array(q) + 0.3)
        result = solver.solve(T_d, np.array(q))
        assert result.success, result.reason


def test_bad_input_is_refused():
    solver = IKSolver(UR3)
    with pytest.raises(ValueError, match='4 x 4'):
        solver.solve(np.eye(3), UR3.home)
    with pytest.raises(ValueError, match='seed'):
        solver.solve(np.eye(4), [0, 0, 0])
    with pytest.raises(ValueError, match='max_iterations'):
        solver.solve(np.eye(4), UR3.home, max_iterations=0)
    with pytest.raises(ValueError, match='step_schedule'):
        IKParams(step_schedule='wild')
    with pytest.raises(ValueError):
        IKParams(max_iterations=0)


@pytest.mark.parametrize('schedule', ['linear', 'constant', 'inverse'])
def test_step_schedules_converge(schedule):
    solver = IKSolver(UR3, IKParams(step_schedule=schedule))
    T_d = UR3.fk([0.4, -0.9, 1.2, 0.3, 0.9, -0.5])
    result = solver.solve(T_d, UR3.home)
    assert result.success, result.reason
    assert math.isfinite(result.position_error_m)


def test_pure_newton_raphson_without_closed_form_seeds():
    """The report's method alone (caller's seed, transit pose, random restarts) still converges on 300 poses."""
    solver = IKSolver(UR3, IKParams(analytic_seeds=False, random_seed=13))
    assert solver.analytic_seeds(UR3.fk(np.ones(6))) == []
    rng = np.random.default_rng(14)
    lower, upper = np.array(UR3.limits.lower), np.array(UR3.limits.upper)
    converged = 0
    for _ in range(300):
        T_d = UR3.fk(rng.uniform(lower, upper))
        result = solver.solve(T_d, rng.uniform(lower, upper))
        if result.success:
            converged += 1
            err_p, err_w = _errors(UR3.fk(result.q), T_d)
            assert err_p <= 1e-3 and err_w <= 0.01
    assert converged >= 297, f'{converged}/300 converged'


def test_closed_form_seeds_are_near_solutions():
    solver = IKSolver(UR3)
    rng = np.random.default_rng(15)
    for _ in range(100):
        q = rng.uniform(np.array(UR3.limits.lower), np.array(UR3.limits.upper))
        T_d = UR3.fk(q)
        seeds = solver.analytic_seeds(T_d, q)
        assert seeds, f'no closed-form seed for {q}'
        assert np.max(np.abs(seeds[0] - q)) < 0.01, 'the nearest seed is the configuration itself'
        for s in seeds:
            err_p, err_w = _errors(UR3.fk(s), T_d)
            assert err_p < 1e-3 and err_w < 1e-2
