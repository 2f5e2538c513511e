"""Running open-loop controls inside MuJoCo and reading the walker's pose from its state.

A whole option's control sequence is known in advance (the gait is open loop), so it runs in one
call of ``mujoco.rollout`` with no Python in the loop. States are MuJoCo's full physics state
(``mjSTATE_FULLPHYSICS``: time, qpos, qvel, actuator activations, plugin state).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from hrl.core import exact
from hrl.envs.field3d.geometry import FALL_TILT_DEG
from hrl.envs.field3d.walker import SERVO_GAMMA, VELOCITY_LIMIT, root_qpos_index

#: The state MuJoCo saves and restores.
STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def get_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The full physics state of ``data``."""
    state = np.empty(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, state, STATE_SPEC)
    return state


def set_state(model: mujoco.MjModel, data: mujoco.MjData, state: np.ndarray) -> None:
    """Restores a full physics state into ``data`` and recomputes the derived quantities."""
    mujoco.mj_setState(model, data, np.asarray(state, float), STATE_SPEC)
    mujoco.mj_forward(model, data)


def qpos_slice(model: mujoco.MjModel) -> slice:
    """Where qpos sits inside a full physics state vector."""
    start = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
    return slice(start, start + model.nq)


def run_controls(model: mujoco.MjModel, data: mujoco.MjData, controls: np.ndarray,
                 actuators: np.ndarray) -> np.ndarray:
    """Steps the physics once per row of ``controls`` inside ``mujoco.rollout``.

    Args:
        model: the model.
        data: the current state; on return it holds the state after the last step.
        controls: position targets, shape ``(n_steps, len(actuators))``.
        actuators: the actuator ids the columns of ``controls`` drive; every other actuator
            keeps its current control.

    Returns:
        The states after each step, shape ``(n_steps, nstate)``.
    """
    controls = np.asarray(controls, float)
    full = np.tile(data.ctrl, (len(controls), 1))
    full[:, actuators] = controls
    initial = get_state(model, data)[None]
    states, _ = mj_rollout.rollout(model, data, initial, full[None])
    set_state(model, data, states[0, -1])
    data.ctrl[:] = full[-1]
    mujoco.mj_forward(model, data)
    return states[0]


#: Physics steps per agent cycle (the server's 0.02 s at our 5 ms step) in :func:`run_clamped`.
AGENT_CYCLE = 0.02


def run_clamped(model: mujoco.MjModel, data: mujoco.MjData, targets: np.ndarray,
                actuators: np.ndarray, qpos_indices: np.ndarray,
                velocity_limit: float = VELOCITY_LIMIT, gamma: float = SERVO_GAMMA,
                cycle: float = AGENT_CYCLE, on_step: Callable[[], None] | None = None) -> None:
    """Steps the physics once per row of ``targets`` with the server's velocity clamp.

    Eq. 1.2 commands ω = γ(α_d − α), and the server clamps ω to ±``velocity_limit``. The
    position actuator's torque is K(γ(u − α) − α̇) for its control u, so setting
    u = α + clip(α_d − α, ±velocity_limit/γ) gives exactly the clamped servo. The control is
    recomputed from the measured angles once per agent cycle (``cycle`` seconds), as the agent
    does; this closes a loop through Python, so it is used only for the stand-up motions (the
    gait's errors stay far below the ~61° where the clamp binds, and it runs open loop in
    ``mujoco.rollout``).

    Args:
        model: the model.
        data: the current state; advanced in place.
        targets: desired angles α_d (rad), shape ``(n_steps, len(actuators))``.
        actuators: the actuator ids the columns drive.
        qpos_indices: the qpos addresses of the actuated joints, in the same order.
        velocity_limit: the clamp on the commanded velocity (rad/s).
        gamma: the servo's γ (s⁻¹).
        cycle: seconds between updates of the control.
        on_step: called after every physics step (e.g. to render), if given.
    """
    limit = velocity_limit / gamma
    every = max(1, int(round(cycle / model.opt.timestep)))
    targets = np.asarray(targets, float)
    for k in range(0, len(targets), every):
        angle = data.qpos[qpos_indices]
        data.ctrl[actuators] = angle + np.clip(targets[k] - angle, -limit, limit)
        n = min(every, len(targets) - k)
        if on_step is None:
            mujoco.mj_step(model, data, n)  # the cycle's steps in one call
            continue
        for _ in range(n):
            mujoco.mj_step(model, data)
            on_step()


def torso_pose(qpos: np.ndarray, root: int) -> tuple[float, float, float, float]:
    """(x, y, heading, tilt) of the torso from a qpos vector.

    heading: rad, counter-clockwise, 0 when the torso's forward axis (its y) points along +y;
    taken from the forward axis projected on the floor. tilt: the angle (rad) between the
    torso's up axis and the vertical.
    """
    w, x, y, z = qpos[root + 3:root + 7]
    # Columns 1 (forward) and 2 (up) of the rotation matrix of the unit quaternion.
    fwd = np.array([2 * (x * y - w * z), 1 - 2 * (x * x + z * z), 2 * (y * z + w * x)])
    up_z = 1 - 2 * (x * x + y * y)
    heading = math.atan2(-fwd[0], fwd[1])
    tilt = exact.acos(up_z)
    return float(qpos[root]), float(qpos[root + 1]), heading, tilt


def first_fall(model: mujoco.MjModel, states: np.ndarray,
               threshold_deg: float = FALL_TILT_DEG) -> int | None:
    """The index of the first state whose torso tilt exceeds ``threshold_deg``, or None."""
    root = root_qpos_index(model)
    q = states[:, qpos_slice(model)]
    w, x, y = q[:, root + 3], q[:, root + 4], q[:, root + 5]
    up_z = 1 - 2 * (x * x + y * y) / (w * w + x * x + y * y + q[:, root + 6] ** 2)
    fallen = np.flatnonzero(up_z < math.cos(math.radians(threshold_deg)))
    return int(fallen[0]) if len(fallen) else None
