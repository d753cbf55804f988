# SPDX-License-Identifier: BSD-3-Clause
"""Screw-axis (product of exponentials) kinematics, after Lynch & Park, *Modern Robotics* (MR), ch. 3-5.

Twists are 6-vectors ``(omega, v)`` (angular part first, MR's convention); a list of screw axes is a 6 x n array whose
columns are the joints (MR's ``Slist``/``Blist``). Transforms are 4 x 4 homogeneous matrices. The functions mirror
MR's ``MatrixExp6``, ``MatrixLog6``, ``FKinSpace``, ``FKinBody``, ``JacobianSpace`` and ``JacobianBody`` with PEP 8
names; each docstring example is MR's own worked example and is run as a unit test (test_arm_kinematics.py).

``ScrewChain`` is the same mathematics specialised for speed (closed-form exponentials of all joints at once,
forward kinematics and space Jacobian in one pass); the IK solver uses it.
"""
import math

import numpy as np

_EPS = 1e-12


def vec_to_so3(w):
    """The 3 x 3 skew-symmetric matrix [w] of a 3-vector (MR ``VecToso3``, Eq. 3.30).

    >>> vec_to_so3([1, 2, 3]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    x, y, z = (float(c) for c in w)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def trans_inv(T):
    """Inverse of a homogeneous transform using R^T (MR ``TransInv``, Eq. 3.64).

    >>> trans_inv([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 3], [0, 0, 0, 1]]).tolist()
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, -3.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    """
    T = np.asarray(T, dtype=float)
    R_t = T[:3, :3].T
    out = np.eye(4)
    out[:3, :3] = R_t
    out[:3, 3] = -R_t @ T[:3, 3]
    return out + 0.0


def adjoint(T):
    """The 6 x 6 adjoint representation [Ad_T] of a transform, for (omega, v) twists (MR ``Adjoint``, Def. 3.20).

    >>> np.round(adjoint([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 3], [0, 0, 0, 1]]), 6).tolist()[3]
    [0.0, 0.0, 3.0, 1.0, 0.0, 0.0]
    """
    T = np.asarray(T, dtype=float)
    R, p = T[:3, :3], T[:3, 3]
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, :3] = vec_to_so3(p) @ R
    out[3:, 3:] = R
    return out


def exp_twist(S, theta=1.0):
    """The transform e^{[S] theta} of a twist S = (omega, v) moved by theta (MR ``MatrixExp6``, Eq. 3.88).

    Closed form: Rodrigues' formula (MR Eq. 3.51) for the rotation and G(theta) v for the translation; a twist with
    omega = 0 is a pure translation v theta.

    >>> (np.round(exp_twist([1, 0, 0, 0, 1.5, 1.5], np.pi / 2), 6) + 0.0).tolist()
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 3.0], [0.0, 0.0, 0.0, 1.0]]
    """
    V = np.asarray(S, dtype=float) * float(theta)
    w, v = V[:3], V[3:]
    out = np.eye(4)
    angle = math.sqrt(w @ w)
    if angle < _EPS:
        out[:3, 3] = v
        return out
    W = vec_to_so3(w / angle)
    W2 = W @ W
    s, c = math.sin(angle), math.cos(angle)
    out[:3, :3] = np.eye(3) + s * W + (1.0 - c) * W2
    out[:3, 3] = (np.eye(3) * angle + (1.0 - c) * W + (angle - s) * W2) @ (v / angle)
    return out + 0.0


def log_rotation(R):
    """The exponential coordinates omega * theta (a 3-vector, |.| <= pi) of a rotation (MR ``MatrixLog3``, 3.2.3.3).

    Near theta = pi the antisymmetric part of R vanishes, so the axis is read from the symmetric part
    (R + R^T) / 2 = cos(theta) I + (1 - cos(theta)) omega omega^T and its sign from the antisymmetric part.

    >>> np.round(log_rotation([[0, 0, 1], [1, 0, 0], [0, 1, 0]]), 6).tolist()
    [1.2092, 1.2092, 1.2092]
    """
    R = np.asarray(R, dtype=float)
    cos_theta = min(1.0, max(-1.0, (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) / 2.0))
    anti = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if cos_theta > 0.999:
        # theta < 0.045: theta / (2 sin theta) = 1/2 + theta^2/12 + O(theta^4)
        sin_half = math.sqrt(anti @ anti) / 2.0
        theta = math.asin(min(1.0, sin_half))
        return anti * (0.5 + theta * theta / 12.0)
    theta = math.acos(cos_theta)
    if cos_theta > -0.999:
        return anti * (theta / (2.0 * math.sin(theta)))
    sym = (R + R.T) / 2.0 - cos_theta * np.eye(3)
    k = int(np.argmax(np.diag(sym)))
    axis = sym[:, k] / math.sqrt(sym[k, k] * (1.0 - cos_theta))
    if axis @ anti < 0.0:
        axis = -axis
    return axis * theta


def log_transform(T):
    """The twist S * theta (a 6-vector) with e^{[S] theta} = T (MR ``MatrixLog6``, Eqs. 3.91-3.92).

    >>> np.round(log_transform([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 3], [0, 0, 0, 1]]), 6).tolist()
    [1.570796, 0.0, 0.0, 0.0, 2.356194, 2.356194]
    """
    T = np.asarray(T, dtype=float)
    w = log_rotation(T[:3, :3])
    p = T[:3, 3]
    theta = math.sqrt(w @ w)
    if theta < 1e-9:
        return np.concatenate([w, p])
    W = vec_to_so3(w)
    if theta < 1e-3:
        coeff = 1.0 / 12.0 + theta * theta / 720.0
    else:
        coeff = (1.0 - (theta / 2.0) / math.tan(theta / 2.0)) / (theta * theta)
    v = p - 0.5 * (W @ p) + coeff * (W @ (W @ p))
    return np.concatenate([w, v]) + 0.0


def fk_space(M, S_list, theta):
    """Forward kinematics in the space frame: T = e^{[S1]t1} ... e^{[Sn]tn} M (MR ``FKinSpace``, Eq. 4.14).

    M: home pose of the end-effector (4 x 4); S_list: 6 x n screw axes in the space frame; theta: n joint values.

    >>> M = [[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]]
    >>> S_list = np.array([[0, 0, 1, 4, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, -1, -6, 0, -0.1]]).T
    >>> (np.round(fk_space(M, S_list, [np.pi / 2, 3, np.pi]), 6) + 0.0).tolist()
    [[0.0, 1.0, 0.0, -5.0], [1.0, 0.0, 0.0, 4.0], [0.0, 0.0, -1.0, 1.685841], [0.0, 0.0, 0.0, 1.0]]
    """
    S_list = np.asarray(S_list, dtype=float)
    T = np.eye(4)
    for i, t in enumerate(theta):
        T = T @ exp_twist(S_list[:, i], t)
    return T @ np.asarray(M, dtype=float)


def fk_body(M, B_list, theta):
    """Forward kinematics in the body frame: T = M e^{[B1]t1} ... e^{[Bn]tn} (MR ``FKinBody``, Eq. 4.16).

    >>> M = [[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]]
    >>> B_list = np.array([[0, 0, -1, 2, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0.1]]).T
    >>> (np.round(fk_body(M, B_list, [np.pi / 2, 3, np.pi]), 6) + 0.0).tolist()
    [[0.0, 1.0, 0.0, -5.0], [1.0, 0.0, 0.0, 4.0], [0.0, 0.0, -1.0, 1.685841], [0.0, 0.0, 0.0, 1.0]]
    """
    B_list = np.asarray(B_list, dtype=float)
    T = np.asarray(M, dtype=float).copy()
    for i, t in enumerate(theta):
        T = T @ exp_twist(B_list[:, i], t)
    return T


def jacobian_space(S_list, theta):
    """The space Jacobian J_s(theta), 6 x n: column i = [Ad_{e^{[S1]t1}...e^{[S(i-1)]t(i-1)}}] S_i (MR Eq. 5.11).

    >>> S_list = np.array([[0, 0, 1, 0, 0.2, 0.2], [1, 0, 0, 2, 0, 3], [0, 1, 0, 0, 2, 1], [1, 0, 0, 0.2, 0.3, 0.4]]).T
    >>> (np.round(jacobian_space(S_list, [0.2, 1.1, 0.1, 1.2]), 4) + 0.0).tolist()[4]
    [0.2, 0.4365, -2.4371, 2.7754]
    """
    S_list = np.asarray(S_list, dtype=float)
    J = S_list.copy()
    T = np.eye(4)
    for i in range(1, S_list.shape[1]):
        T = T @ exp_twist(S_list[:, i - 1], theta[i - 1])
        J[:, i] = adjoint(T) @ S_list[:, i]
    return J


def jacobian_body(B_list, theta):
    """The body Jacobian J_b(theta), 6 x n: column i = [Ad_{e^{-[Bn]tn}...e^{-[B(i+1)]t(i+1)}}] B_i (MR Eq. 5.18).

    >>> B_list = np.array([[0, 0, 1, 0, 0.2, 0.2], [1, 0, 0, 2, 0, 3], [0, 1, 0, 0, 2, 1], [1, 0, 0, 0.2, 0.3, 0.4]]).T
    >>> (np.round(jacobian_body(B_list, [0.2, 1.1, 0.1, 1.2]), 4) + 0.0).tolist()[3]
    [2.3259, 1.6681, 0.5641, 0.2]
    """
    B_list = np.asarray(B_list, dtype=float)
    n = B_list.shape[1]
    J = B_list.copy()
    T = np.eye(4)
    for i in range(n - 2, -1, -1):
        T = T @ exp_twist(B_list[:, i + 1], -theta[i + 1])
        J[:, i] = adjoint(T) @ B_list[:, i]
    return J


def body_screws(M, S_list):
    """Screw axes in the end-effector frame at home, B_i = [Ad_{M^-1}] S_i (MR Eq. 4.15).

    >>> M = [[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]]
    >>> S_list = np.array([[0, 0, 1, 4, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, -1, -6, 0, -0.1]]).T
    >>> (np.round(body_screws(M, S_list).T, 6) + 0.0).tolist()
    [[0.0, 0.0, -1.0, 2.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0, 0.1]]
    """
    return adjoint(trans_inv(M)) @ np.asarray(S_list, dtype=float)


class ScrewChain:
    """A serial chain of revolute and prismatic joints (S_list, M), precomputed for fast FK and space Jacobians.

    All joint exponentials are evaluated at once in closed form (MR Eq. 3.51 and 3.88, with [w] and [w]^2
    precomputed), and the space Jacobian's columns come from the running product in the same pass (MR Eq. 5.11).

    >>> M = [[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]]
    >>> chain = ScrewChain(np.array([[0, 0, 1, 4, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, -1, -6, 0, -0.1]]).T, M)
    >>> T, J = chain.fk_jacobian([np.pi / 2, 3, np.pi])
    >>> bool(np.allclose(T, fk_space(M, chain.S_list, [np.pi / 2, 3, np.pi])))
    True
    """

    def __init__(self, S_list, M):
        S_list = np.asarray(S_list, dtype=float)
        if S_list.ndim != 2 or S_list.shape[0] != 6:
            raise ValueError(f'S_list must be 6 x n (columns are joints), got shape {S_list.shape}')
        M = np.asarray(M, dtype=float)
        if M.shape != (4, 4):
            raise ValueError(f'M must be 4 x 4, got shape {M.shape}')
        self.S_list = S_list
        self.M = M
        self.n = S_list.shape[1]
        w = S_list[:3].T.copy()
        v = S_list[3:].T.copy()
        norms = np.linalg.norm(w, axis=1)
        revolute = norms > 1e-9
        if np.any(revolute & (np.abs(norms - 1.0) > 1e-6)):
            raise ValueError(f'revolute screw axes need |omega| = 1, got {norms.tolist()}')
        self._w = w
        self._v = v
        self._W = np.array([vec_to_so3(wi) for wi in w])
        self._W2 = self._W @ self._W
        self._Wv = np.einsum('ijk,ik->ij', self._W, v)
        self._W2v = np.einsum('ijk,ik->ij', self._W2, v)
        self._revolute = revolute.astype(float)
        self._R = np.empty((self.n, 3, 3))
        self._p = np.empty((self.n, 3))

    def _joint_transforms(self, theta):
        """Rotation and translation of e^{[S_i] theta_i} for every joint at once (MR Eqs. 3.51, 3.88)."""
        theta = np.asarray(theta, dtype=float)
        s = np.sin(theta) * self._revolute
        c1 = (1.0 - np.cos(theta)) * self._revolute
        R = np.add(np.eye(3), s[:, None, None] * self._W + c1[:, None, None] * self._W2, out=self._R)
        p = np.add(theta[:, None] * self._v, c1[:, None] * self._Wv + (theta - s)[:, None] * self._W2v, out=self._p)
        return R, p

    def _tool_pose(self, R, p):
        """T_sb from the product of the joints' transforms (R, p) and the home pose M."""
        T = np.empty((4, 4))
        T[:3, :3] = R @ self.M[:3, :3]
        T[:3, 3] = R @ self.M[:3, 3] + p
        T[3] = (0.0, 0.0, 0.0, 1.0)
        return T

    def fk(self, theta):
        """T_sb(theta) (MR Eq. 4.14)."""
        R_i, p_i = self._joint_transforms(theta)
        R = R_i[0]
        p = p_i[0]
        for i in range(1, self.n):
            p = R @ p_i[i] + p
            R = R @ R_i[i]
        return self._tool_pose(R, p)

    def fk_jacobian(self, theta):
        """(T_sb, J_s) at theta in one pass: Ad of the running product applied to each screw axis (MR Eq. 5.11)."""
        R_i, p_i = self._joint_transforms(theta)
        J = np.empty((6, self.n))
        J[:, 0] = self.S_list[:, 0]
        R = R_i[0]
        p = p_i[0]
        w, v = self._w, self._v
        for i in range(1, self.n):
            wi = R @ w[i]
            J[:3, i] = wi
            # [Ad_T] (w, v) = (R w, p x R w + R v)
            J[3:, i] = (p[1] * wi[2] - p[2] * wi[1], p[2] * wi[0] - p[0] * wi[2], p[0] * wi[1] - p[1] * wi[0])
            J[3:, i] += R @ v[i]
            p = R @ p_i[i] + p
            R = R @ R_i[i]
        return self._tool_pose(R, p), J
