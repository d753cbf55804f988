# SPDX-License-Identifier: BSD-3-Clause
"""Suction cup: attach the block when the enabled cup touches its top face, hold it rigidly, release it.

Contact test (``top_face_contact``), cup tip pose T_world_tip with its x axis the approach direction:
1. the block's top face is the face whose outward normal n is nearest world +z; its centre c = p + (s/2) n;
2. the cup points into it: -x_tip . n >= cos(max_tilt_rad);
3. the tip is on the face: gap = (tip - c) . n within [-max_penetration_m, range_m] (the arm is kinematic and
   passes through things, so a slightly pressed cup still counts), and inside the face: |(tip - c) . a| <= s/2 -
   edge_margin_m along both face axes a.
While enabled and holding, the block follows the cup kinematically (T_world_block = T_world_tip T_tip_block with
T_tip_block frozen at the attach instant; the block is out of the ODE contact set meanwhile). Disabling releases
it with the velocity it had from the last two steps; ODE then lets it fall and settle. The suction sensor
(``held``) is True exactly while the block is held.

Example (cup straight down on the top face of a block at the origin):
    >>> import numpy as np
    >>> T = np.eye(4); T[:3, :3] = [[0, 1, 0], [0, 0, -1], [-1, 0, 0]]; T[:3, 3] = (0.01, 0.0, 0.051)
    >>> top_face_contact(T, np.array([0.0, 0.0, 0.025]), np.eye(3), 0.05)[0]
    True
"""
import dataclasses
import math

import numpy as np


@dataclasses.dataclass
class SuctionParams:
    range_m: float = 0.003              # the cup seals this far above the face
    max_penetration_m: float = 0.02     # ... and this far "into" it (the kinematic arm does not stop on contact)
    max_tilt_rad: float = 0.35          # cup axis vs the face normal
    edge_margin_m: float = 0.005        # the cup's centre must be this far inside the face's edges


def top_face_contact(T_world_tip, block_position, block_R, size, params: SuctionParams = SuctionParams()):
    """(touching, gap_m, lateral (2,)) of the cup tip against the block's top face (see the module docstring)."""
    R = np.asarray(block_R, dtype=float)
    k = int(np.argmax(np.abs(R[2, :])))
    n = R[:, k] * np.sign(R[2, k])
    centre = np.asarray(block_position, dtype=float) + 0.5 * size * n
    d = np.asarray(T_world_tip, dtype=float)[:3, 3] - centre
    gap = float(d @ n)
    axes = [R[:, j] for j in range(3) if j != k]
    lateral = np.array([float(d @ a) for a in axes])
    cos_tilt = -float(np.asarray(T_world_tip)[:3, 0] @ n)
    half = 0.5 * size - params.edge_margin_m
    touching = (cos_tilt >= math.cos(params.max_tilt_rad) and -params.max_penetration_m <= gap <= params.range_m
                and bool(np.all(np.abs(lateral) <= half)))
    return touching, gap, lateral


class SuctionCup:
    """Enable flag + attach/hold/release state; ``update()`` once per physics step."""

    def __init__(self, block_size, params: SuctionParams = None):
        self.params = params or SuctionParams()
        self.size = float(block_size)
        self.enabled = False
        self.held = False
        self._T_tip_block = None
        self._last = None       # (t, T_world_block) of the last held step
        self._velocity = (np.zeros(3), np.zeros(3))

    def enable(self, on):
        self.enabled = bool(on)

    def update(self, t, T_world_tip, block_position, block_R):
        """One step. Returns ('hold', T_world_block), ('release', (v, w)) or (None, None) for the physics."""
        if self.held and not self.enabled:
            self.held = False
            self._T_tip_block = None
            self._last = None
            return 'release', self._velocity
        if not self.enabled:
            return None, None
        if not self.held:
            touching, _, _ = top_face_contact(T_world_tip, block_position, block_R, self.size, self.params)
            if not touching:
                return None, None
            T_block = np.eye(4)
            T_block[:3, :3], T_block[:3, 3] = block_R, block_position
            T_tip = np.asarray(T_world_tip, dtype=float)
            T_tip_inv = np.eye(4)
            T_tip_inv[:3, :3] = T_tip[:3, :3].T
            T_tip_inv[:3, 3] = -T_tip[:3, :3].T @ T_tip[:3, 3]
            self._T_tip_block = T_tip_inv @ T_block
            self.held = True
        T_world_block = np.asarray(T_world_tip) @ self._T_tip_block
        if self._last is not None and t > self._last[0]:
            dt = t - self._last[0]
            v = (T_world_block[:3, 3] - self._last[1][:3, 3]) / dt
            dR = T_world_block[:3, :3] @ self._last[1][:3, :3].T
            w = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / (2.0 * dt)
            self._velocity = (v, w)
        self._last = (t, T_world_block)
        return 'hold', T_world_block

    def drop(self):
        """Forget the held block at once (the block was teleported); the cup stays enabled or not as it was."""
        self.held = False
        self._T_tip_block = None
        self._last = None
        self._velocity = (np.zeros(3), np.zeros(3))
