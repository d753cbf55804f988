# SPDX-License-Identifier: BSD-3-Clause
"""Numerical inverse kinematics: the report's modified Newton-Raphson (MR section 6.2.2) with damped least squares.

For a target T_sd (tool pose in ur3_base_link) and a seed q, each iteration
1. computes T_sb(q) and the space Jacobian (MR Eqs. 4.14, 5.11) in one pass, with closed-form exponentials;
2. forms the error e = (w_err, p_err): w_err = log(R_sd R_sb^T) (MR ``MatrixLog3``, space frame), p_err = p_sd - p_sb,
   and the matching Jacobian J = [J_w; J_v - [p_sb] J_w] (rows: the tool point's angular and linear velocity);
3. stops when |p_err| <= position_tolerance_m and |w_err| <= orientation_tolerance_rad: success is judged by the
   magnitude of the transformation error, as in the report;
4. solves dq = J^T (J J^T + lambda^2 I)^-1 e: plain Newton away from singularities, damped least squares near them
   (Nakamura & Hanafusa 1986: lambda = damping (1 - w / w0) when the manipulability w = |det J| < w0), the damping
   fading with the error (Levenberg-Marquardt style) so the last steps stay quadratic;
5. normalises the step: if |dq| exceeds max_step_rad * a (a = the attempt number, i.e. the seed's index), dq is
   scaled to that length - the report's "Jacobian step normalised and scaled by the attempt number": the first
   attempt takes short, smooth steps, later ones longer;
6. keeps q inside the joint limits (joints with a full turn of range wrap, the others clip).
A seed whose error has not halved for stall_iterations iterations is abandoned. The first batch of seeds is the
caller's (plus any extra) and, for an arm with the UR3's axis layout, the up to 8 closed-form solutions of the
nominal UR geometry (``_ur_closed_form``: the screw axes' ~0.1 mm offsets ignored, so they are ~0.2 mm off and
Newton polishes them in one or two steps); when several seeds converge together the one nearest the caller's seed
wins, so the arm stays on its branch. Then come the transit pose and seeded random configurations, batch_size at a
time (numpy iterates a batch at once). ``analytic_seeds=False`` leaves the report's method alone. A target beyond
the arm's longest reach is refused at once; if no seed converges the result says so, with the closest errors: an
unconverged q is never reported as a solution.
"""
import dataclasses
import math
from typing import Optional, Sequence

import numpy as np

from alandr.arm.kinematics import log_rotation


@dataclasses.dataclass(frozen=True)
class IKParams:
    """Solver settings (units in the names). Not ROS parameters: arm_node uses these defaults."""

    max_iterations: int = 40               # per batch of seeds
    max_attempts: int = 33                 # seeds tried before giving up
    position_tolerance_m: float = 1e-4
    orientation_tolerance_rad: float = 1e-3
    max_step_rad: float = 0.7              # step length cap on the first attempt, times the attempt number
    damping: float = 0.05                  # lambda at an exact singularity
    manipulability_threshold: float = 1e-3  # damping starts below this |det J| (median over the workspace 3e-3)
    step_schedule: str = 'linear'          # how the step length cap scales with the attempt number
    stall_iterations: int = 15             # abandon a seed whose error has not halved in this many iterations
    batch_size: int = 16                   # seeds iterated together after the caller's
    damping_error_scale: float = 0.1       # damping is scaled by min(1, (|p_err| + |w_err|) / this)
    random_seed: int = 0                   # for the random restart configurations
    analytic_seeds: bool = True            # add the closed-form UR solutions (nominal geometry) as seeds

    def __post_init__(self):
        if self.max_iterations < 1 or self.max_attempts < 1 or self.stall_iterations < 1:
            raise ValueError('IK: max_iterations, max_attempts and stall_iterations must be >= 1')
        for name in ('position_tolerance_m', 'orientation_tolerance_rad', 'max_step_rad', 'manipulability_threshold'):
            if not getattr(self, name) > 0:
                raise ValueError(f'IK: {name} must be positive, got {getattr(self, name)!r}')
        if self.damping < 0:
            raise ValueError(f'IK: damping must be >= 0, got {self.damping!r}')
        if self.step_schedule not in ('linear', 'constant', 'inverse'):
            raise ValueError(f'IK: step_schedule must be linear, constant or inverse, got {self.step_schedule!r}')


@dataclasses.dataclass
class IKResult:
    """``q`` is a solution only when ``success``; otherwise it is the closest configuration found."""

    success: bool
    q: np.ndarray
    position_error_m: float
    orientation_error_rad: float
    iterations: int                # total over all attempts
    attempts: int
    reason: str                    # 'converged', 'out of reach: ...', 'no convergence: ...'


def _reach_bound(chain):
    """(centre, radius): no configuration puts the tool point farther than radius from centre (on joint 1's axis).

    Each link carries a point of the next joint's axis at a fixed distance from a point of its own axis, so the
    sum of these distances (taken along the chain at home) bounds the reach (triangle inequality).
    """
    points = []
    target = chain.M[:3, 3]
    for i in range(chain.n - 1, -1, -1):
        w, v = chain.S_list[:3, i], chain.S_list[3:, i]
        q_axis = np.cross(w, v)                          # the point of the axis closest to the origin (v = -w x q)
        q_near = q_axis + w * (w @ (target - q_axis))    # the point of the axis closest to the next point
        points.append(q_near)
        target = q_near
    points = points[::-1] + [chain.M[:3, 3]]
    radius = sum(float(np.linalg.norm(b - a)) for a, b in zip(points[:-1], points[1:]))
    return points[0], radius


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def _cross(a, b):
    """Row-wise cross product of (..., 3) arrays (cheaper than np.cross for small batches)."""
    return a[..., _I1] * b[..., _I2] - a[..., _I2] * b[..., _I1]


class IKSolver:
    """Newton-Raphson IK for one all-revolute arm; reuse one solver for many targets (it holds the restart RNG).

    Seeds are iterated in batches with numpy (the caller's seed and extra seeds first, then the transit pose and
    random configurations), so "several seeds before giving up" costs little more than one.
    """

    def __init__(self, model, params: IKParams = IKParams()):
        self.model = model
        self.params = params
        chain = model.chain
        S = chain.S_list
        n = chain.n
        w = S[:3].T.copy()
        v = S[3:].T.copy()
        if not np.allclose(np.linalg.norm(w, axis=1), 1.0, atol=1e-6):
            raise ValueError('IK: every joint must be revolute (|omega| = 1)')
        self._n = n
        self._M = chain.M
        # per joint: [w, 0] and [q, 1], q = w x v a point of the axis (v = -w x q), as two columns of a 4 x 2
        axis_and_point = np.zeros((n, 4, 2))
        axis_and_point[:, :3, 0] = w
        axis_and_point[:, :3, 1] = np.cross(w, v)
        axis_and_point[:, 3, 1] = 1.0
        self._axis0 = axis_and_point[0, :3].T.copy()         # (2, 3)
        self._axis_rest = axis_and_point[1:]
        # e^{[S_j] t} as [R | p] (3 x 4, row-major) = [1, sin t, 1 - cos t, t, t - sin t] @ basis_j  (MR 3.51, 3.88)
        W = np.array([[[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]] for a in w], dtype=float)
        W2 = W @ W
        basis = np.zeros((n, 5, 3, 4))
        basis[:, 0, :, :3] = np.eye(3)
        basis[:, 1, :, :3] = W
        basis[:, 2, :, :3] = W2
        basis[:, 2, :, 3] = np.einsum('jab,jb->ja', W, v)
        basis[:, 3, :, 3] = v
        basis[:, 4, :, 3] = np.einsum('jab,jb->ja', W2, v)
        self._basis = basis.reshape(n, 5, 12)
        lim = model.limits
        self._lower = np.asarray(lim.lower, dtype=float)
        self._upper = np.asarray(lim.upper, dtype=float)
        self._wraps = lim.wraps
        self._clip_lower = np.where(self._wraps, -np.inf, self._lower)
        self._clip_upper = np.where(self._wraps, np.inf, self._upper)
        self._rng = np.random.default_rng(params.random_seed)
        self._bound = _reach_bound(chain)
        self._eye6 = np.eye(6)
        self._buffers = {}
        self._ur = _ur_geometry(model) if params.analytic_seeds else None

    def _limit(self, q):
        """Wrap the full-turn joints into [lower, lower + 2 pi), clip the others (q: (..., n))."""
        if self._wraps.any():
            q = np.where(self._wraps, self._lower + np.mod(q - self._lower, 2 * math.pi), q)
        return np.minimum(np.maximum(q, self._clip_lower), self._clip_upper)

    def random_configuration(self, count=None):
        """Uniformly random configuration(s) within the joint limits, from the solver's seeded RNG."""
        size = None if count is None else (count, self._n)
        return self._rng.uniform(self._lower, self._upper, size=size)

    def _buffer(self, K):
        if K not in self._buffers:
            E = np.empty((K, self._n, 4, 4))
            E[:, :, 3] = (0.0, 0.0, 0.0, 1.0)
            coef = np.empty((K, self._n, 1, 5))
            coef[..., 0, 0] = 1.0
            self._buffers[K] = (E, np.empty((K, self._n, 4, 4)), coef, np.empty((K, 6, self._n)),
                                np.empty((K, 6)))
        return self._buffers[K]

    def fk_jacobian_batch(self, Q):
        """Tool poses T (K, 4, 4) and tool-point Jacobians J (K, 6, n) for configurations Q (K, n).

        J's rows are (w, v_tool): w is the space Jacobian's angular part (MR Eq. 5.11), v_tool = w_j x (p - q_j)
        is the velocity of the tool point p for a unit rate of revolute joint j through axis point q_j. The
        returned arrays are reused by the next call with the same K.
        """
        K, n = Q.shape
        E, C, coef, J, _ = self._buffer(K)
        s = np.sin(Q)
        coef[..., 0, 1] = s
        coef[..., 0, 2] = 1.0 - np.cos(Q)
        coef[..., 0, 3] = Q
        coef[..., 0, 4] = Q - s
        E[:, :, :3, :] = (coef @ self._basis).reshape(K, n, 3, 4)
        C[:, 0] = E[:, 0]
        for j in range(1, n):
            np.matmul(C[:, j - 1], E[:, j], out=C[:, j])
        T = C[:, n - 1] @ self._M
        moved = C[:, :n - 1, :3, :] @ self._axis_rest                      # (K, n-1, 3, 2): axes and points
        J[:, :3, 0] = self._axis0[0]
        J[:, :3, 1:] = moved[..., 0].transpose(0, 2, 1)
        d = T[:, None, :3, 3] - moved[..., 1]
        axes = moved[..., 0]
        J[:, 3:, 1:] = (axes[..., _I1] * d[..., _I2] - axes[..., _I2] * d[..., _I1]).transpose(0, 2, 1)
        a, d0 = self._axis0[0], T[:, :3, 3] - self._axis0[1]
        J[:, 3:, 0] = a[_I1] * d0[:, _I2] - a[_I2] * d0[:, _I1]
        return T, J

    @staticmethod
    def _rotation_errors(R, R_d):
        """Space-frame rotation errors w with e^{[w]} R = R_d, i.e. log(R_d R^T), for R (K, 3, 3) (MR MatrixLog3)."""
        Re = R_d @ R.transpose(0, 2, 1)
        cos_theta = np.minimum(np.maximum((np.einsum('kii->k', Re) - 1.0) * 0.5, -1.0), 1.0)
        anti = Re[:, _I2, _I1] - Re[:, _I1, _I2]
        theta = np.arccos(cos_theta)
        factor = np.where(theta < 1e-4, 0.5, theta / (2.0 * np.maximum(np.sqrt(1.0 - cos_theta * cos_theta), 1e-12)))
        w = factor[:, None] * anti
        if cos_theta.min() < -0.999:                    # near theta = pi: the axis from the symmetric part
            for k in np.flatnonzero(cos_theta < -0.999):
                w[k] = log_rotation(Re[k])
        return w

    def _out_of_reach(self, p):
        centre, radius = self._bound
        d = float(np.linalg.norm(p - centre))
        if d > radius + 1e-6:
            return f'out of reach: target {d:.3f} m from the shoulder, the arm reaches at most {radius:.3f} m'
        return None

    def _errors(self, q, R_d, p_d):
        T = self.model.chain.fk(q)
        w_err = self._rotation_errors(T[None, :3, :3], R_d)[0]
        return float(np.linalg.norm(p_d - T[:3, 3])), float(np.linalg.norm(w_err))

    def analytic_seeds(self, T_target, q_near=None):
        """Closed-form solutions for the nominal UR geometry (up to 8), within the limits, nearest q_near first.

        Sub-millimetre offsets of the screw axes are ignored, so these are seeds (about 0.2 mm off), not solutions.
        """
        if self._ur is None:
            return []
        solutions = _ur_closed_form(self._ur, np.asarray(T_target, dtype=float))
        if not solutions:
            return []
        Q = np.array(solutions)
        Q = np.where(self._wraps, self._lower + np.mod(Q - self._lower, 2 * math.pi), Q)
        Q -= np.where(Q > self._upper, 2 * math.pi, 0.0)     # a clipped joint may still fit one turn away
        Q += np.where(Q < self._lower, 2 * math.pi, 0.0)
        inside = np.all((Q >= self._lower - 1e-6) & (Q <= self._upper + 1e-6), axis=1)
        Q = np.minimum(np.maximum(Q[inside], self._lower), self._upper)
        if q_near is not None and len(Q) > 1:
            d = np.abs(Q - q_near)
            d = np.where(self._wraps, np.minimum(d, 2 * math.pi - d), d)
            Q = Q[np.argsort((d * d).sum(axis=1), kind='stable')]
        return list(Q)

    def _batches(self, q0, extra_seeds, T_target):
        p = self.params
        first = [q0] + [self._limit(np.asarray(s, dtype=float)) for s in extra_seeds]
        first += self.analytic_seeds(T_target, q0)
        n_first = min(len(first), p.max_attempts)
        yield np.array(first[:n_first])
        remaining = p.max_attempts - n_first
        rows = [self.model.home]
        while remaining > 0:
            k = min(p.batch_size, remaining)
            if k > len(rows):
                rows += list(self.random_configuration(k - len(rows)))
            yield np.array(rows[:k])
            rows = []
            remaining -= k

    def solve(self, T_target, q_seed, max_iterations: Optional[int] = None,
              extra_seeds: Sequence[Sequence[float]] = ()) -> IKResult:
        """Joint angles that put the tool at T_target (4 x 4, ur3_base_link), starting from q_seed.

        max_iterations: per batch of seeds (default params.max_iterations). extra_seeds are tried with q_seed in
        the first batch; then the transit pose and random configurations, params.batch_size at a time, until
        params.max_attempts seeds have been tried. Among seeds converging at the same iteration the earliest wins.
        """
        iterations, T_d, q0 = self._checked_inputs(T_target, q_seed, max_iterations)
        R_d, p_d = T_d[:3, :3], T_d[:3, 3]
        far = self._out_of_reach(p_d)
        if far:
            return IKResult(False, q0, *self._errors(q0, R_d, p_d), 0, 0, far)
        best = (math.inf, q0, math.inf, math.inf)
        total = 0
        tried = 0
        for Q in self._batches(q0, extra_seeds, T_d):
            result, best, total = self._solve_batch(Q, q0, R_d, p_d, iterations, tried, best, total)
            if result is not None:
                return result
            tried += Q.shape[0]
        _, q_best, err_p, err_w = best
        return IKResult(False, q_best, err_p, err_w, total, tried,
                        f'no convergence: {tried} seeds, at most {iterations} iterations each, '
                        f'closest {err_p * 1000:.2f} mm / {err_w:.4f} rad')

    def _checked_inputs(self, T_target, q_seed, max_iterations):
        """(iterations per batch, T_target as a float array, q_seed within the limits); ValueError on bad input."""
        iterations = self.params.max_iterations if max_iterations is None else int(max_iterations)
        if iterations < 1:
            raise ValueError(f'IK: max_iterations must be >= 1, got {max_iterations!r}')
        T_d = np.asarray(T_target, dtype=float)
        if T_d.shape != (4, 4) or not np.all(np.isfinite(T_d)):
            raise ValueError(f'IK: target must be a finite 4 x 4 transform, got {T_target!r}')
        q0 = np.asarray(q_seed, dtype=float)
        if q0.shape != (self._n,) or not np.all(np.isfinite(q0)):
            raise ValueError(f'IK: seed must be {self._n} finite joint angles, got {q_seed!r}')
        return iterations, T_d, self._limit(q0)

    def _solve_batch(self, Q, q0, R_d, p_d, iterations, tried, best, total):
        """Iterates the seeds Q (K, n), attempts tried + 1 .. tried + K, until one converges or all stall.

        best = (score, q, |p_err|, |w_err|) is the closest configuration so far and total the iterations so far.
        Returns (the converged IKResult or None, the updated best, the updated total).
        """
        p = self.params
        tol_p, tol_w = p.position_tolerance_m, p.orientation_tolerance_rad
        tol_p2, tol_w2 = tol_p * tol_p, tol_w * tol_w
        K = Q.shape[0]
        attempts = tried + 1 + np.arange(K)
        max_step = p.max_step_rad * _step_scale(attempts, p.step_schedule)
        stall_best = np.full(K, np.inf)
        stall_count = np.zeros(K, dtype=int)
        active = np.ones(K, dtype=bool)
        e = self._buffer(K)[4]
        for iteration in range(iterations + 1):
            T, J = self.fk_jacobian_batch(Q)
            err_p2, err_w2 = self._pose_errors(T, R_d, p_d, e)
            done = (err_p2 <= tol_p2) & (err_w2 <= tol_w2)
            if done.any() and (iteration > 0 or K == 1):
                k = self._nearest_converged(Q, q0, done)
                return (IKResult(True, Q[k].copy(), math.sqrt(err_p2[k]), math.sqrt(err_w2[k]), total,
                                 int(attempts[k]), 'converged'), best, total)
            err_p, err_w = np.sqrt(err_p2), np.sqrt(err_w2)
            score = err_p / tol_p + err_w / tol_w
            k = int(np.argmin(score))
            if score[k] < best[0]:
                best = (score[k], Q[k].copy(), float(err_p[k]), float(err_w[k]))
            improved = score < 0.5 * stall_best
            stall_best = np.where(improved, score, stall_best)
            stall_count = np.where(improved, 0, stall_count + 1)
            active &= stall_count < p.stall_iterations
            if iteration == iterations or not active.any():
                break
            total += 1
            Q = self._limit(Q + self._newton_step(J, e, err_p, err_w, max_step, active))
        return None, best, total

    def _pose_errors(self, T, R_d, p_d, e):
        """Fills e (K, 6) with (w_err, p_err) of the poses T (K, 4, 4); returns the squares |p_err|^2, |w_err|^2."""
        e_w = e[:, :3]
        e_w[...] = self._rotation_errors(T[:, :3, :3], R_d)
        e_p = e[:, 3:]
        np.subtract(p_d, T[:, :3, 3], out=e_p)
        sq = e * e
        return sq[:, 3:].sum(axis=1), sq[:, :3].sum(axis=1)

    def _nearest_converged(self, Q, q0, done):
        """Index of the converged (done) row of Q nearest the caller's seed q0, wrapping joints measured the short way.

        Several converge at once (the closed-form seeds, after one polishing step): the nearest keeps the arm on its
        branch.
        """
        d = np.abs(Q - q0)
        d = np.where(self._wraps, np.minimum(d, 2 * math.pi - d), d)
        return int(np.argmin(np.where(done, (d * d).sum(axis=1), np.inf)))

    def _newton_step(self, J, e, err_p, err_w, max_step, active):
        """The step dq (K, n) for errors e (K, 6): damped least squares, cut to max_step, zero for stalled seeds."""
        p = self.params
        w0 = p.manipulability_threshold
        # damped least squares near singularities (Nakamura & Hanafusa 1986: lambda from the manipulability
        # |det J|), fading with the error so the last steps are pure Newton
        manipulability = np.abs(np.linalg.det(J))
        A = J @ J.transpose(0, 2, 1)
        if manipulability.min() < w0:
            lam2 = np.where(manipulability < w0, (p.damping * (1.0 - manipulability / w0)) ** 2, 0.0)
            lam2 *= np.minimum(1.0, (err_p + err_w) / p.damping_error_scale)
            A += lam2[:, None, None] * self._eye6
        try:
            x = np.linalg.solve(A, e[:, :, None])
        except np.linalg.LinAlgError:
            x = np.linalg.pinv(A) @ e[:, :, None]  # J J^T singular (damping 0 at a singularity): minimum-norm step
        dq = (J.transpose(0, 2, 1) @ x)[..., 0]
        norm = np.sqrt((dq * dq).sum(axis=1))
        scale = np.where(active, np.minimum(1.0, max_step / np.maximum(norm, 1e-300)), 0.0)
        return dq * scale[:, None]


def _ur_geometry(model):
    """Nominal UR parameters read off the screw axes, or None when the axes do not have the UR3 layout."""
    S = model.S_list
    w = S[:3].T
    q = np.cross(w, S[3:].T)
    layout = ([0, 0, 1], [1, 0, 0], [1, 0, 0], [1, 0, 0], [0, 0, 1], [1, 0, 0])
    if S.shape[1] != 6 or not all(abs(abs(float(wi @ li)) - 1.0) < 1e-9 for wi, li in zip(w, layout)):
        return None
    if not (np.allclose(w[1], w[2]) and np.allclose(w[1], w[3]) and w[1][0] < 0 and w[0][2] > 0 and w[4][2] > 0
            and w[5][0] < 0 and np.allclose(model.M[:3, :3], np.eye(3))):
        return None
    return {
        'q1': q[0], 'h1': float(q[1, 2]), 'y2': float(q[1, 1]), 'a2': float(q[2, 2] - q[1, 2]),
        'a3': float(q[3, 2] - q[2, 2]), 'd5': float(q[5, 2] - q[3, 2]), 'd4': float(q[4, 0] - q[0, 0]),
        'tip_from_wrist': model.M[:3, 3] - np.array([q[4, 0], q[5, 1], q[5, 2]]),
    }


def _ur_closed_form(g, T):
    """Up to 8 joint vectors for tool pose T, nominal UR geometry g (UR3 layout: axes z, -x, -x, -x, z, -x).

    R = Rz(t1) Rx(-(t2 + t3 + t4)) Rz(t5) Rx(-t6). W = p - R (tip offset) is the wrist-2/wrist-3 crossing; it lies
    d4 off the plane of joints 2-4, which gives t1 (two ways). Rz(-t1) R = Rx(a) Rz(b) Rx(c) gives t5 = b (two
    signs), t2 + t3 + t4 = -a and t6 = -c. The wrist-1 point W - d5 (0, -sin a, cos a) and the shoulder give the
    planar two-link problem for t2, t3 (elbow up / down); t4 = -a - t2 - t3.
    """
    R, p = T[:3, :3], T[:3, 3]
    W = p - R @ g['tip_from_wrist']
    wx, wy = W[0] - g['q1'][0], W[1] - g['q1'][1]
    r = math.hypot(wx, wy)
    d4, d5, a2, a3 = g['d4'], g['d5'], g['a2'], g['a3']
    if r < abs(d4) - 1e-3:        # within 1 mm of the boundary the nominal geometry still gives a seed
        return []
    phi = math.atan2(wy, wx)
    offset = math.acos(min(1.0, d4 / r))
    out = []
    for t1 in (phi + offset, phi - offset):
        c1, s1 = math.cos(t1), math.sin(t1)
        Rz_inv = np.array([[c1, s1, 0.0], [-s1, c1, 0.0], [0.0, 0.0, 1.0]])
        Rp = Rz_inv @ R
        Wp = Rz_inv @ np.array([wx, wy, W[2]])
        cb = min(1.0, max(-1.0, Rp[0, 0]))
        sb_abs = math.sqrt(1.0 - cb * cb)
        for sb in (sb_abs, -sb_abs):
            t5 = math.atan2(sb, cb)
            if sb_abs < 1e-9:                   # wrist singularity: only a + c is defined; put it all in a
                a, c = math.atan2(Rp[2, 1], Rp[1, 1]), 0.0
            else:
                a = math.atan2(Rp[2, 0] / sb, Rp[1, 0] / sb)
                c = math.atan2(Rp[0, 2] / sb, -Rp[0, 1] / sb)
            Y = Wp[1] + d5 * math.sin(a) - g['y2']
            Z = Wp[2] - d5 * math.cos(a) - g['h1']
            c3 = (Y * Y + Z * Z - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
            if abs(c3) > 1.0 + 1e-2:
                continue
            c3 = min(1.0, max(-1.0, c3))
            for t3 in (math.acos(c3), -math.acos(c3)):
                t2 = math.atan2(Y, Z) - math.atan2(a3 * math.sin(t3), a2 + a3 * math.cos(t3))
                out.append(np.array([t1, t2, t3, -a - t2 - t3, t5, -c]))
    return out


def _step_scale(attempts, schedule):
    """The report's step scaling by the attempt number a: 'linear' (a), 'constant', 'inverse' (1/a)."""
    a = np.asarray(attempts, dtype=float)
    if schedule == 'linear':
        return a
    if schedule == 'constant':
        return np.ones_like(a)
    if schedule == 'inverse':
        return 1.0 / a
    raise ValueError(f'IK: step_schedule must be linear, constant or inverse, got {schedule!r}')


def ik_newton(model, T_target, q_seed, max_iterations=None, params: IKParams = IKParams()) -> IKResult:
    """One-shot convenience wrapper: ``IKSolver(model, params).solve(T_target, q_seed, max_iterations)``.

    >>> from alandr.arm.ur3 import load_ur3
    >>> ur3 = load_ur3('/nonexistent.yaml')
    >>> q_true = np.array([0.3, -0.6, 1.1, -0.4, 0.8, 0.2])
    >>> result = ik_newton(ur3, ur3.fk(q_true), ur3.home, max_iterations=40)
    >>> result.success, bool(np.linalg.norm(ur3.fk(result.q)[:3, 3] - ur3.fk(q_true)[:3, 3]) < 1e-3)
    (True, True)
    >>> far = np.eye(4)
    >>> far[:3, 3] = (1.0, 0.0, 0.2)
    >>> result = ik_newton(ur3, far, ur3.home)
    >>> result.success, result.reason.split(':')[0]
    (False, 'out of reach')
    """
    return IKSolver(model, params).solve(T_target, q_seed, max_iterations)
