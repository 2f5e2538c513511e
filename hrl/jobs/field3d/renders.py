"""The renders of the humanoid and its fields (chapter 1's pictures, Figs. 1.1 and 1.2).

Images, and the pixels of the robot's joint anchors, from MuJoCo's offscreen renderer.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pandas as pd

from hrl.core import checks, exact
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d import standup, walker
from hrl.envs.field3d.body import Body


def _render(model, data, size: tuple[int, int], lookat, distance: float, azimuth: float,
            elevation: float) -> np.ndarray:
    """An RGB render (height, width, 3) of the scene from a free camera."""
    height, width = size
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    with mujoco.Renderer(model, height, width) as r:
        cam = mujoco.MjvCamera()
        cam.lookat[:] = lookat
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        r.update_scene(data, cam)
        return r.render().copy()


def robot_view(model, data, azimuth: float, height: int, width: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """A render of the robot and the pixel (u, v) of each of its 22 joint anchors.

    The anchors in Table 1.1's order (:data:`walker.JOINT_NAMES`).
    """
    cam = mujoco.MjvCamera()
    torso = data.xpos[model.body("nao/torso").id]
    cam.lookat[:] = [torso[0], torso[1], 0.27]
    cam.distance, cam.azimuth, cam.elevation = 0.8, azimuth, 0.0
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    with mujoco.Renderer(model, height, width) as r:
        r.update_scene(data, cam)
        image = r.render().copy()
        glcam = r.scene.camera[0]
        pos, fwd, up = (np.array(glcam.pos), np.array(glcam.forward), np.array(glcam.up))
        top, near = glcam.frustum_top, glcam.frustum_near
    right = np.cross(fwd, up)
    pixels = []
    for name in walker.JOINT_NAMES:
        p = data.xanchor[model.joint("nao/" + name).id] - pos
        z = exact.dot(p, fwd)
        x, y = exact.dot(p, right) * near / z, exact.dot(p, up) * near / z
        pixels.append((width / 2 + x / top * height / 2, height / 2 - y / top * height / 2))
    return image, np.array(pixels)


#: Where Fig. 1.1's robots stand, (x, y, heading), and the camera (azimuth, elevation,
#: distance, look-at point) over the football field.
FOOTBALL_ROBOTS = {"red/": (-0.6, 0.25, -np.pi / 2), "blue/": (2.0, -1.0, np.pi / 2 + 0.4)}
FOOTBALL_CAMERA = (90.0, -33.0, 11.6, (0.0, 0.4, 0.0))


@dataclasses.dataclass(frozen=True)
class Renders:
    """The chapter's renders, one unit per figure, as uint8 RGB arrays in the unit's file.

    Units: Fig. 1.1 ('football': the football field, two robots and the ball, after 0.5 s for
    the feet to settle), Fig. 1.3 ('robot': the calibrated robot from the front and its right
    side, with each joint anchor's pixel), Fig. 2.2 ('field': the task field in perspective and
    from above, the robot placed by ``env.body.stand``) and Fig. 1.C ('standup': frames of one
    stand-up attempt from the back and one from the front, each the first seeded drop that
    lies on that side). One row per image: the figure, the array's name, its frames, height
    and width, and (stand-ups) the attempt's simulated seconds.
    """

    figures: tuple[str, ...] = ("football", "robot", "field", "standup")
    """The figures, in unit order."""
    football_size: tuple[int, int] = (720, 1280)
    """Fig. 1.1's (height, width) in pixels."""
    field_size: tuple[int, int] = (720, 960)
    """Fig. 2.2's (height, width) in pixels."""
    field_seed: int = 0
    """Seed of the field task (Fig. 2.2)."""
    field_pose: tuple[float, float, float] = (1.2, 2.2, -0.4)
    """Where the robot stands in Fig. 2.2: (x, y, heading)."""
    robot_height: int = 660
    """Fig. 1.3's views' height in pixels."""
    robot_widths: tuple[int, int] = (330, 320)
    """Fig. 1.3's views' widths: from the front, from the right side."""
    standup_size: tuple[int, int] = (300, 400)
    """Each stand-up frame's (height, width)."""
    standup_every: float = 0.75
    """Seconds between the stand-up frames."""

    def __post_init__(self):
        own = "Renders"
        for field in ("football_size", "field_size", "robot_widths", "standup_size"):
            checks.sequence(own, field, getattr(self, field), length=2, low=1, integer=True)
        checks.number(own, "robot_height", self.robot_height, low=1, integer=True)
        checks.number(own, "field_seed", self.field_seed, low=0, integer=True)
        checks.sequence(own, "field_pose", self.field_pose, length=3)
        checks.number(own, "standup_every", self.standup_every, low=0, low_open=True)

    @property
    def units(self) -> int:
        """One unit per figure."""
        return len(self.figures)

    def run(self, unit: int) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
        """The figure's images and their rows."""
        figure = self.figures[unit]
        arrays, seconds = getattr(self, f"_{figure}")(), {}
        if figure == "standup":
            arrays, seconds = arrays
        rows = [{"figure": figure, "image": key,
                 "frames": a.shape[0] if a.ndim == 4 else 1,
                 "height": a.shape[-3], "width": a.shape[-2],
                 "sim_seconds": seconds.get(key, np.nan)}
                for key, a in arrays.items() if a.dtype == np.uint8]
        return pd.DataFrame(rows), arrays

    def _football(self) -> dict[str, np.ndarray]:
        from dm_control import mjcf

        from hrl.envs.field3d import arena

        config = arena.FootballConfig()
        body = walker.walker_config("calibrated")
        root, _ = arena.build_football_field(config, body)
        physics = mjcf.Physics.from_mjcf_model(root)
        m, d = physics.model.ptr, physics.data.ptr
        stance = np.deg2rad(gait_lib.stance_deg(gait_lib.gait_parameters("calibrated")))
        arena.place_football_scene(m, d, body, stance, FOOTBALL_ROBOTS, (0.0, 0.0),
                                   config.ball_radius)
        for _ in range(int(round(0.5 / m.opt.timestep))):  # the feet settle on the grass
            mujoco.mj_step(m, d)
        azimuth, elevation, distance, lookat = FOOTBALL_CAMERA
        return {"image": _render(m, d, self.football_size, lookat, distance, azimuth,
                                 elevation)}

    def _field(self) -> dict[str, np.ndarray]:
        from hrl.envs.field3d.config import HumanoidFieldConfig
        from hrl.envs.field3d.env import HumanoidField

        env = HumanoidField(seed=self.field_seed, config=HumanoidFieldConfig())
        env.reset()
        x, y, heading = self.field_pose
        env.body.stand((x, y), heading)
        m, d = env.physics.model.ptr, env.physics.data.ptr
        return {"perspective": _render(m, d, self.field_size, (2.5, 2.3, 0.0), 6.8, 90.0, -45.0),
                "top": _render(m, d, self.field_size, (2.5, 2.5, 0.0), 7.2, 90.0, -90.0)}

    def _robot(self) -> dict[str, np.ndarray]:
        w = Body.variant("calibrated")
        w.stand()
        out = {}
        for name, azimuth, width in (("front", -90.0, self.robot_widths[0]),
                                     ("side", 180.0, self.robot_widths[1])):
            out[name], out[f"{name}_anchors"] = robot_view(w.model, w.data, azimuth,
                                                           self.robot_height, width)
        return out

    def _standup(self) -> tuple[dict[str, np.ndarray], dict[str, float]]:
        w = Body.variant("calibrated")
        m, d = w.model, w.data
        frames, seconds = {}, {}
        height, width = self.standup_size
        with mujoco.Renderer(m, height, width) as r:
            for side in ("back", "front"):
                for seed in range(20):  # the first seeded drop that ends lying on that side
                    standup.drop_lying(m, d, np.random.default_rng(seed), side, w.stance_deg)
                    if standup.lying_pose(m, d) == side:
                        break
                cam = mujoco.MjvCamera()
                up = d.xmat[m.body("nao/torso").id].reshape(3, 3)[:, 2]
                cam.azimuth = math.degrees(math.atan2(up[1], up[0])) + 120.0
                cam.distance, cam.elevation = 0.85, -20.0
                images = []

                def snap(model, data, _cam=cam, _images=images):
                    torso = data.xpos[model.body("nao/torso").id]
                    _cam.lookat[:] = [torso[0], torso[1], 0.1 + 0.45 * torso[2]]
                    r.update_scene(data, _cam)
                    _images.append(r.render().copy())

                seconds[side] = w.get_up(on_step=snap, every=self.standup_every).seconds
                frames[side] = np.stack(images)
        return frames, seconds
