"""The 3D field task (thesis §1.3, §2.3.2): a Nao-like humanoid walking in a dm-control field.

:mod:`hrl.envs.field3d.config` (the task's settings and geometry) imports without MuJoCo; the
simulation (:mod:`hrl.envs.field3d.env` and what it uses) needs the ``3d`` extra. Rendering
without a display uses Mesa's EGL or OSMesa: when ``MUJOCO_GL`` is unset and there is no
display, it defaults to ``egl`` here.
"""

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"
