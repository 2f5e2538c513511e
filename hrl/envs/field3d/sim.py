"""Running open-loop controls inside MuJoCo and reading the walker's pose from its state.

A whole option's control sequence is known in advance (the gait is open loop), so it runs in one
call of ``mujoco.rollout`` with no Python in the loop. States are MuJoCo's full physics state
(``mjSTATE_FULLPHYSICS``: time, qpos, qvel, actuator activations, plugin state).
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from hrl.envs.field3d.walker import root_qpos_index

#: The state MuJoCo saves and restores.
STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
#: Torso tilt from vertical (deg) beyond which the walker counts as fallen.
FALL_TILT_DEG = 60.0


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
    heading = float(np.arctan2(-fwd[0], fwd[1]))
    tilt = float(np.arccos(np.clip(up_z, -1.0, 1.0)))
    return float(qpos[root]), float(qpos[root + 1]), heading, tilt


def first_fall(model: mujoco.MjModel, states: np.ndarray,
               threshold_deg: float = FALL_TILT_DEG) -> int | None:
    """The index of the first state whose torso tilt exceeds ``threshold_deg``, or None."""
    root = root_qpos_index(model)
    q = states[:, qpos_slice(model)]
    w, x, y = q[:, root + 3], q[:, root + 4], q[:, root + 5]
    up_z = 1 - 2 * (x * x + y * y) / (w * w + x * x + y * y + q[:, root + 6] ** 2)
    fallen = np.flatnonzero(up_z < np.cos(np.deg2rad(threshold_deg)))
    return int(fallen[0]) if len(fallen) else None


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [−π, π)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi
