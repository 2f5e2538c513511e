"""Tests of what the 3D figures are built from: Fig. 1.1's football field and Fig. 1.3's labels."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from dm_control import mjcf  # noqa: E402

from hrl.analysis import ch1_figures  # noqa: E402
from hrl.envs.field3d import arena, gait, sim, walker  # noqa: E402


@pytest.fixture(scope="module")
def football():
    config = arena.FootballConfig()
    body = walker.walker_config("calibrated")
    root, prefixes = arena.build_football_field(config, body)
    physics = mjcf.Physics.from_mjcf_model(root)
    return config, body, prefixes, physics.model.ptr, physics.data.ptr


def test_football_field_geometry(football):
    config, _, prefixes, model, _ = football
    assert prefixes == ["red/", "blue/"]
    floor = model.geom("floor")
    assert floor.size[:2] == pytest.approx([6.0 + config.border, 4.0 + config.border])
    # the boundary lines enclose 12 × 8 m
    xs = [model.geom_pos[model.geom(f"boundary{i}").id] for i in range(4)]
    assert sorted(round(abs(p[0]), 6) for p in xs) == [0.0, 0.0, 6.0, 6.0]
    assert sorted(round(abs(p[1]), 6) for p in xs) == [0.0, 0.0, 4.0, 4.0]
    for name, x in (("goal_yellow", -6.0), ("goal_blue", 6.0)):
        left = model.geom_pos[model.geom(f"{name}_post_left").id]
        right = model.geom_pos[model.geom(f"{name}_post_right").id]
        # the posts stand on the goal line; the gap between them is the goal's width
        assert abs(left[0] - x) == pytest.approx(config.post_radius)
        assert (right[1] - left[1]) - 2 * config.post_radius == pytest.approx(config.goal_width)
        assert model.geom_size[model.geom(f"{name}_post_left").id][1] * 2 == pytest.approx(
            config.goal_height)
    hinges = [model.joint(i).name for i in range(model.njnt)
              if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    for prefix in prefixes:
        assert sorted(h for h in hinges if h.startswith(prefix)) == sorted(
            prefix + n for n in walker.JOINT_NAMES)
    assert (model.jnt_type == mujoco.mjtJoint.mjJNT_FREE).sum() == 3  # two robots and the ball


def test_football_scene_places_robots_standing_and_the_ball(football):
    config, body, prefixes, model, data = football
    stance = np.deg2rad(gait.stance_deg(gait.gait_parameters("calibrated")))
    robots = {"red/": (-1.0, 0.5, -np.pi / 2), "blue/": (2.0, -1.0, 0.3)}
    arena.place_football_scene(model, data, body, stance, robots, (0.2, -0.1),
                               config.ball_radius)
    for _ in range(int(round(0.5 / model.opt.timestep))):
        mujoco.mj_step(model, data)
    for prefix, (x, y, heading) in robots.items():
        root = arena.free_joint_qpos(model, prefix + "torso")
        px, py, yaw, tilt = sim.torso_pose(data.qpos, root)
        assert (px, py) == pytest.approx((x, y), abs=0.03)
        assert np.angle(np.exp(1j * (yaw - heading))) == pytest.approx(0.0, abs=0.05)
        assert np.rad2deg(tilt) < 40  # standing, leaning as the stance does
        np.testing.assert_allclose(data.qpos[walker.joint_qpos_indices(model, prefix)], stance,
                                   atol=0.05)
    ball = arena.free_joint_qpos(model, "ball")
    assert data.qpos[ball:ball + 3] == pytest.approx([0.2, -0.1, config.ball_radius], abs=2e-3)


def test_football_config_rejects_bad_sizes():
    with pytest.raises(ValueError):
        arena.FootballConfig(length=0)
    with pytest.raises(ValueError):
        arena.FootballConfig(goal_width=9.0)
    with pytest.raises(ValueError):
        arena.build_football_field(robots=3)


def test_fig_1_3_labels_every_joint_once():
    groups = ch1_figures.robot_label_groups("LR")
    joints = [j for names, _ in groups for j in names]
    assert sorted(joints) == sorted(walker.JOINT_NAMES)
    # joints in one label share an anchor in the model
    physics = mjcf.Physics.from_mjcf_model(walker.standalone())
    model, data = physics.model.ptr, physics.data.ptr
    mujoco.mj_forward(model, data)
    for names, _ in groups:
        anchors = [data.xanchor[model.joint("nao/" + n).id] for n in names]
        np.testing.assert_allclose(anchors, [anchors[0]] * len(anchors), atol=1e-9)
    assert ch1_figures.short_names(["RLEG1", "RLEG2", "RLEG3"]) == "RLEG1, 2, 3"


def test_label_spread_keeps_gaps_and_bounds():
    rng = np.random.default_rng(1)
    for _ in range(50):
        wanted = sorted(rng.uniform(0, 100, size=6))
        out = ch1_figures.spread(wanted, gap=12.0, low=5.0, high=95.0)
        assert np.all(np.diff(out) >= 12.0 - 1e-9)
        assert out[0] >= 5.0 - 1e-9 and out[-1] <= 95.0 + 1e-9
    # labels already far apart stay where their anchors are
    assert ch1_figures.spread([10.0, 50.0, 90.0], 12.0, 0.0, 100.0) == [10.0, 50.0, 90.0]
