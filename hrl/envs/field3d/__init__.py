"""The 3D field task (thesis §1.3, §2.3.2): a Nao-like humanoid walking in a dm-control field.

Needs the ``3d`` extra (MuJoCo and dm-control). Rendering without a display uses Mesa's EGL or
OSMesa: when ``MUJOCO_GL`` is unset and there is no display, it defaults to ``egl`` here.
"""

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from hrl.envs.field3d.env import HumanoidField  # noqa: E402

__all__ = ["HumanoidField"]
