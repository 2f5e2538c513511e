"""Tests of the 3D field: the robot model, the gait, the task and the environment."""

import dataclasses
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import unittest  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from dm_control import mjcf  # noqa: E402
from dm_env import test_utils  # noqa: E402

from hrl.envs.field3d import arena, gait, geometry, sim, standup, walker  # noqa: E402
from hrl.envs.field3d.body import SETTLE_TIME, Body  # noqa: E402
from hrl.envs.field3d.config import HumanoidFieldConfig  # noqa: E402
from hrl.envs.field3d.env import HumanoidField  # noqa: E402
from hrl.jobs.field3d import measure  # noqa: E402


@pytest.fixture(scope="module")
def model_and_data():
    physics = mjcf.Physics.from_mjcf_model(walker.standalone())
    model = physics.model.ptr
    return model, mujoco.MjData(model)


# ------------------------------------------------------------------------------ the robot
def test_model_has_table_1_1_joints_with_their_ranges(model_and_data):
    model, _ = model_and_data
    hinges = [model.joint(i).name for i in range(model.njnt)
              if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert sorted(hinges) == sorted("nao/" + n for n in walker.JOINT_NAMES)
    assert len(hinges) == 22
    for name in walker.JOINT_NAMES:
        lo, hi = np.rad2deg(model.joint("nao/" + name).range)
        assert (lo, hi) == pytest.approx(walker.JOINT_RANGES_DEG[name], abs=1e-9)
        assert model.jnt_limited[model.joint("nao/" + name).id]


def test_model_ranges_match_thesis_table():
    # The server's ranges and the thesis's printed Table 1.1 coincide (see walker.JOINT_TABLE).
    assert walker.JOINT_RANGES_DEG == walker.THESIS_TABLE_RANGES_DEG


def test_total_mass_within_one_percent(model_and_data):
    model, _ = model_and_data
    assert model.body_mass.sum() == pytest.approx(walker.TOTAL_MASS, rel=0.01)
    assert model.body_mass.sum() == pytest.approx(4.6071, abs=1e-3)


def test_actuator_torque_is_the_servo_law(model_and_data):
    model, data = model_and_data
    rng = np.random.default_rng(0)
    mujoco.mj_resetData(model, data)
    qadr, dadr = walker.joint_qpos_indices(model), walker.joint_dof_indices(model)
    act = walker.actuator_indices(model)
    ranges = np.deg2rad(np.array([walker.JOINT_RANGES_DEG[n] for n in walker.JOINT_NAMES]))
    angle = rng.uniform(ranges[:, 0], ranges[:, 1])
    target = rng.uniform(ranges[:, 0], ranges[:, 1])
    velocity = rng.uniform(-2, 2, size=22)
    data.qpos[qadr], data.qvel[dadr], data.ctrl[act] = angle, velocity, target
    mujoco.mj_forward(model, data)
    k, gamma = walker.WalkerConfig().servo_gain, 0.1 * 180 / np.pi
    expected = np.clip(k * (gamma * (target - angle) - velocity), -10, 10)
    np.testing.assert_allclose(data.actuator_force[act], expected, atol=1e-9)
    assert np.any(np.abs(expected) == 10) and np.any(np.abs(expected) < 10)
    # One joint by hand: K=5, error 0.1 rad, velocity 0.2 rad/s -> 5(5.7296*0.1 - 0.2) = 1.8648.
    data.qpos[qadr[0]], data.qvel[dadr[0]], data.ctrl[act[0]] = 0.0, 0.2, 0.1
    mujoco.mj_forward(model, data)
    assert data.actuator_force[act[0]] == pytest.approx(1.86479, abs=1e-4)


def test_bad_walker_values_raise():
    with pytest.raises(ValueError, match="servo_gain"):
        walker.WalkerConfig(servo_gain=0)
    with pytest.raises(ValueError, match="'nope'"):
        walker.walker_config("nope")


# ------------------------------------------------------------------------------ the gait
def _col(name):
    return walker.JOINT_NAMES.index(name)


def test_literal_gait_against_hand_computed_eq_1_1():
    p = gait.gait_parameters("literal")
    # t = 0.125 s is a quarter period: sin(π/2) = 1, sin(π/2 + π/2) = 0, sin(π/2 + π) = -1.
    a = gait.joint_targets_deg(np.array([0.0, 0.125]), "forward", p)
    # Left hip pitch: 4 sin(0)+60 + (-4) sin(π/2) = 56 at t=0; 4·1+60 + (-4)·0 = 64 at 0.125.
    assert a[:, _col("LLEG2")] == pytest.approx([56.0, 64.0])
    # Right hip pitch (phase +π): 4 sin(π)+60 - 4 sin(3π/2) = 64; 4 sin(3π/2)+60 - 4 sin(2π) = 56.
    assert a[:, _col("RLEG2")] == pytest.approx([64.0, 56.0])
    # Left knee: -8 sin(0) - 50 = -50; -8·1 - 50 = -58. Ankle: 18 - 4 = 14; 4 + 18 = 22.
    assert a[:, _col("LLEG4")] == pytest.approx([-50.0, -58.0])
    assert a[:, _col("LLEG5")] == pytest.approx([14.0, 22.0])
    assert a[:, _col("LARM1")] == pytest.approx([-90.0, -90.0])
    assert a[:, _col("LLEG3")] == pytest.approx([0.0, 0.0])
    # Left gait: hip roll -4 sin(π/2) = -4 at t=0, ankle roll +4; the right leg the opposite.
    b = gait.joint_targets_deg(0.0, "left", p)
    assert (b[_col("LLEG3")], b[_col("LLEG6")]) == pytest.approx((-4.0, 4.0))
    assert (b[_col("RLEG3")], b[_col("RLEG6")]) == pytest.approx((4.0, -4.0))
    c = gait.joint_targets_deg(0.0, "backward", p)
    assert c[_col("LLEG2")] == pytest.approx(64.0)


def test_gait_is_periodic_and_scaled():
    p = gait.GaitParameters(step_scale=2.0, sagittal_scale=3.0, hip_pitch_offset=50.0)
    t = np.linspace(0, 0.5, 7)
    a = gait.joint_targets_deg(t, "forward", p)
    np.testing.assert_allclose(a, gait.joint_targets_deg(t + 0.5, "forward", p), atol=1e-9)
    # Left hip pitch at t=0: 2·4 sin 0 + 50 - 3·4 sin(π/2) = 38.
    assert a[0, _col("LLEG2")] == pytest.approx(38.0)


def test_turn_overlay_stays_in_hip_yaw_pitch_range():
    p = gait.GaitParameters(turn_overlay=8.0, turn_phase=0.0)
    t = np.linspace(0, 0.5, 101)
    a = gait.joint_targets_deg(t, "left", p)[:, _col("LLEG1")]
    assert a.max() == pytest.approx(0.0, abs=1e-9) and a.min() == pytest.approx(-16.0, abs=1e-3)
    assert np.all(gait.joint_targets_deg(t, "forward", p)[:, _col("LLEG1")] == 0)


def test_unknown_gait_names_raise():
    with pytest.raises(ValueError, match="'sideways'"):
        gait.joint_targets_deg(0.0, "sideways")
    with pytest.raises(ValueError, match="'thesis'"):
        gait.gait_parameters("thesis")


def test_option_controls_shape_and_units():
    u = gait.option_controls("right", gait.GaitParameters(), 0.005)
    assert u.shape == (400, 22)
    assert u[0, _col("LLEG4")] == pytest.approx(np.deg2rad(-50.0))


# ------------------------------------------------------------------------------ geometry
def test_option_displacement_by_hand():
    # Facing +x (heading -π/2): forward is +x, the robot's left is +y.
    start = (1.0, 1.0, -np.pi / 2)
    along, across, turn = measure.option_displacement(start, (1.3, 1.1, -np.pi / 2 + 0.2),
                                                      "forward")
    assert (along, across, turn) == pytest.approx((0.3, 0.1, 0.2))
    along, across, _ = measure.option_displacement(start, (1.0, 1.25, -np.pi / 2), "left")
    assert (along, across) == pytest.approx((0.25, 0.0))
    _, _, turn = measure.option_displacement((0, 0, 3.0), (0, 0, -3.0), "right")
    assert turn == pytest.approx(2 * np.pi - 6.0)


def test_corners_in_torso_frame_by_hand():
    config = geometry.FieldConfig()
    # At (1, 2) facing +y: f1 = (0, 5) is 1 m left, 3 m ahead; f2 = (5, 5) is 4 m right.
    np.testing.assert_allclose(geometry.field_state(config, 1.0, 2.0, 0.0), [-1, 3, 4, 3])
    # Facing +x (heading -π/2): ahead is +x, right is -y.
    np.testing.assert_allclose(geometry.field_state(config, 1.0, 2.0, -np.pi / 2),
                               [-3, -1, -3, 4], atol=1e-12)


def test_field_geometry():
    config = geometry.FieldConfig()
    (a, b) = config.obstacles
    assert a[3] - a[2] == pytest.approx(5 / 3) and b[3] - b[2] == pytest.approx(5 / 3)
    assert b[2] - a[3] == pytest.approx(5 / 3)  # the doorway
    x0, x1, y0, y1 = config.start_area
    assert 0 < x0 < x1 < 2.5 and 0 < y0 < y1 < 5


def test_standup_keyframes_interpolate():
    a = standup.keyframe_angles_deg(np.array([0.6, 3.0]), "back")
    # Hip pitch from the back: 0 at 0.4 s to 89 at 0.8 s -> 44.5 at 0.6; 89 -> 35 over
    # 2.5..3.5 s -> 62 at 3.0.
    assert a[:, _col("LLEG2")] == pytest.approx([44.5, 62.0])
    assert a[:, _col("RLEG2")] == pytest.approx([44.5, 62.0])
    with pytest.raises(ValueError, match="'side'"):
        standup.keyframe_angles_deg(0.0, "side")


def test_mirror_motion_swaps_sides_and_negates_rolls():
    motion = {"LARM2": ((0.0, 0.0), (1.0, 80.0)), "RLEG3": ((0.0, -10.0),),
              "LEG2": ((0.0, 30.0),), "LLEG4": ((0.0, -100.0),)}
    mirrored = standup.mirror_motion(motion)
    assert mirrored == {"RARM2": ((0.0, -0.0), (1.0, -80.0)), "LLEG3": ((0.0, 10.0),),
                        "LEG2": ((0.0, 30.0),), "RLEG4": ((0.0, -100.0),)}
    # The mirrored angles stay inside the mirrored joint's range.
    lo, hi = walker.JOINT_RANGES_DEG["RARM2"]
    assert lo <= -80.0 <= hi
    assert standup.mirror_motion(mirrored) == {k: tuple((t, a + 0.0) for t, a in v)
                                               for k, v in motion.items()}


def test_run_clamped_applies_the_velocity_clamp(model_and_data):
    # One agent cycle: the control is α + clip(α_d − α, ±6.14/γ), so the servo's torque is
    # K(clip(γ(α_d − α), ±6.14) − α̇) as long as it stays under the 10 N·m cap.
    model, data = model_and_data
    walker.place_standing(model, data, np.deg2rad(gait.stance_deg()), (0, 0), 0.0)
    act, qadr = walker.actuator_indices(model), walker.joint_qpos_indices(model)
    dadr = walker.joint_dof_indices(model)
    angle = data.qpos[qadr].copy()
    target = angle.copy()
    j = _col("LARM1")
    target[j] = angle[j] + np.deg2rad(150.0)  # far beyond the ~61° where the clamp binds
    data.qvel[:] = 0.0
    sim.run_clamped(model, data, target[None], act, qadr)
    limit = walker.VELOCITY_LIMIT / walker.SERVO_GAMMA
    assert data.ctrl[act[j]] == pytest.approx(angle[j] + limit)
    gain = walker.WalkerConfig().servo_gain
    mujoco.mj_forward(model, data)
    expected = gain * (walker.SERVO_GAMMA * (data.ctrl[act[j]] - data.qpos[qadr[j]])
                       - data.qvel[dadr[j]])
    assert data.actuator_force[act[j]] == pytest.approx(min(expected, 10.0), rel=1e-6)


@pytest.mark.parametrize("side", ["back", "front"])
def test_physical_standup_gets_up(side):
    w = Body.variant("calibrated")
    stance = gait.stance_deg(w.gait_params)
    standup.drop_lying(w.model, w.data, np.random.default_rng(0), side, stance)
    assert not standup.is_upright(w.model, w.data)
    before = w.sim_time
    result = w.get_up()
    assert w.sim_time == pytest.approx(before + result.seconds)
    assert result.side == side and result.success
    assert standup.is_upright(w.model, w.data)
    assert result.turns == (1 if side == "back" else 0)
    assert result.seconds == pytest.approx(
        standup.LYING_SETTLE + result.turns * standup.TURNS["back"][1]
        + standup.MOTION_DURATION + standup.BLEND_DURATION + standup.HOLD_DURATION, abs=0.02)


def test_recover_falls_back_to_an_assisted_standup_after_every_attempt_fails(monkeypatch):
    w = Body.variant("calibrated")
    standup.drop_lying(w.model, w.data, np.random.default_rng(0), "back", w.stance_deg)
    failed = standup.StandupResult("back", False, 3.0, 0)
    monkeypatch.setattr(standup, "get_up", lambda *args, **kwargs: failed)
    before = w.sim_time
    recovery = w.recover()
    assert recovery.assisted and recovery.standups == 0
    assert len(recovery.attempts) == standup.MAX_ATTEMPTS
    assert standup.is_upright(w.model, w.data)  # put on its feet where it lay
    expected = standup.MAX_ATTEMPTS * 3.0 + SETTLE_TIME
    assert recovery.seconds == pytest.approx(expected)
    assert w.sim_time == pytest.approx(before + expected)


def test_an_option_stops_at_the_fall():
    w = Body.variant("calibrated")
    w.stand((0.0, 0.0), 0.0)
    # Pushed hard sideways, the robot passes the fall threshold within the option.
    free = int(np.flatnonzero(w.model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0])
    w.data.qvel[w.model.jnt_dofadr[free]] = 3.0
    move = w.option("forward")
    assert move.fell and 0 < move.seconds < gait.OPTION_DURATION
    assert sim.first_fall(w.model, sim.get_state(w.model, w.data)[None]) == 0
    upright = Body.variant("calibrated")
    upright.stand((0.0, 0.0), 0.0)
    walked = upright.option("forward")
    assert not walked.fell and walked.seconds == pytest.approx(gait.OPTION_DURATION)


# ------------------------------------------------------------------------------ walking
def test_forward_options_move_the_robot_forward():
    w = Body.variant("calibrated")
    records = measure.chained_options(w, ["forward"] * 3)
    assert not any(r.fell for r in records)
    assert sum(r.along for r in records) > 0.4
    assert all(abs(r.across) < 0.1 for r in records)


def test_rollout_matches_stepping_in_python(model_and_data):
    model, data = model_and_data
    stance = np.deg2rad(gait.stance_deg())
    walker.place_standing(model, data, stance, (0, 0), 0.0)
    start = sim.get_state(model, data)
    act = walker.actuator_indices(model)
    controls = gait.option_controls("forward", gait.GaitParameters(), model.opt.timestep)[:40]
    states = sim.run_controls(model, data, controls, act)
    sim.set_state(model, data, start)
    for u in controls:
        data.ctrl[act] = u
        mujoco.mj_step(model, data)
    np.testing.assert_allclose(states[-1], sim.get_state(model, data), atol=1e-8)


# ------------------------------------------------------------------------------ the env
SHORT = HumanoidFieldConfig(time_limit=10.0)


class HumanoidFieldContractTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return HumanoidField(seed=3, config=SHORT)

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(8):
            yield int(rng.integers(0, 4))


def test_same_seed_same_trajectory():
    def run(seed):
        env = HumanoidField(seed=seed, config=SHORT)
        out = [env.reset().observation]
        for a in (0, 2, 1, 3):
            out.append(env.step(a).observation)
        return np.array(out), env.pose(), env.sim_time

    a, b, c = run(7), run(7), run(8)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1] and a[2] == b[2]
    assert not np.allclose(a[0][0], c[0][0])


def test_env_start_reward_and_bad_action():
    env = HumanoidField(seed=1, config=SHORT)
    ts = env.reset()
    x, y, heading = env.pose()
    x0, x1, y0, y1 = env.config.field.start_area
    assert x0 <= x <= x1 and y0 <= y <= y1 and abs(heading) < 0.05
    np.testing.assert_allclose(ts.observation,
                               geometry.field_state(env.config.field, x, y, heading))
    ts = env.step(0)
    assert env.sim_time == pytest.approx(2.0) and ts.reward == 0.0
    for bad in (4, -1, 1.5, 1.0, True):
        with pytest.raises(ValueError, match=r"action must be an integer, one of 0 \(forward\)"):
            env.step(bad)


def test_env_fall_runs_a_physical_standup():
    env = HumanoidField(seed=1, config=SHORT)
    env.reset()
    m, d = env.physics.model.ptr, env.physics.data.ptr
    stance = gait.stance_deg(gait.gait_parameters("calibrated"))
    standup.drop_lying(m, d, np.random.default_rng(0), "front", stance, xy=(1.5, 2.5))
    env.step(0)
    assert env.falls == 1 and env.standups == 1 and env.standup_attempts == 1
    assert env.assisted_standups == 0
    assert standup.is_upright(m, d)
    assert env.sim_time > standup.MOTION_DURATION


def test_goal_pays_and_ends():
    env = HumanoidField(seed=1, config=SHORT)
    env.reset()
    walker.place_standing(env.physics.model.ptr, env.physics.data.ptr,
                          np.deg2rad(gait.stance_deg(gait.gait_parameters("calibrated"))),
                          (4.0, 4.0), 0.0)
    ts = env.step(1)
    assert ts.last() and ts.reward == 1000.0 and ts.discount == 0.0


# ------------------------------------------------------------------------------ rendering
def test_offscreen_rendering_works(model_and_data):
    model, data = model_and_data
    walker.place_standing(model, data, np.deg2rad(gait.stance_deg()), (0, 0), 0.0)
    try:
        renderer = mujoco.Renderer(model, 48, 64)
    except Exception as error:  # noqa: BLE001 - any GL loading failure means "no backend"
        pytest.skip(f"no OpenGL backend for MUJOCO_GL={os.environ.get('MUJOCO_GL')}: {error}")
    with renderer:
        cam = mujoco.MjvCamera()
        cam.lookat[:] = [0, 0, 0.25]
        cam.distance, cam.azimuth, cam.elevation = 1.0, -90.0, 0.0
        renderer.update_scene(data, cam)
        image = renderer.render()
    assert image.shape == (48, 64, 3)
    # The robot is lighter than the dark background at the image's centre column.
    assert image.std() > 5 and image[:, 28:36].mean() > image[:, :4].mean()


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(servo_gain=NAN), "servo_gain", "nan"), (dict(servo_gain=INF), "servo_gain", "inf"),
    (dict(foot_scale=NAN), "foot_scale", "nan"), (dict(foot_scale=0.0), "foot_scale", "0.0"),
    (dict(armature=NAN), "armature", "nan"), (dict(armature=-0.01), "armature", "-0.01"),
    (dict(friction=NAN), "friction", "nan"), (dict(friction=0.0), "friction", "0.0"),
    (dict(timestep=NAN), "timestep", "nan"), (dict(timestep=INF), "timestep", "inf"),
    (dict(timestep="0.005"), "timestep", "'0.005'"),
])
def test_walker_config_checks_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("WalkerConfig", field, shown):
        walker.WalkerConfig(**kwargs)


@pytest.mark.parametrize("field", ["step_scale", "sagittal_scale", "lateral_scale",
                                   "hip_pitch_offset", "lateral_hip_pitch_offset",
                                   "turn_overlay", "turn_phase"])
@pytest.mark.parametrize("value,shown", [(NAN, "nan"), (INF, "inf"), (-INF, "-inf"),
                                         ("1", "'1'"), (True, "True")])
def test_gait_parameters_check_every_field(field, value, shown, raises_naming):
    with raises_naming("GaitParameters", field, shown):
        gait.GaitParameters(**{field: value})


@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(length=NAN), "length", "nan"), (dict(width=INF), "width", "inf"),
    (dict(goal_width=NAN), "goal_width", "nan"), (dict(goal_width=8.0), "goal_width", "8.0"),
    (dict(goal_height=0.0), "goal_height", "0.0"), (dict(goal_depth=NAN), "goal_depth", "nan"),
    (dict(post_radius=NAN), "post_radius", "nan"), (dict(ball_radius=INF), "ball_radius", "inf"),
    (dict(ball_mass=0.0), "ball_mass", "0.0"), (dict(line_width=NAN), "line_width", "nan"),
    (dict(centre_circle_radius=-1.0), "centre_circle_radius", "-1.0"),
    (dict(border=NAN), "border", "nan"), (dict(border=-0.5), "border", "-0.5"),
])
def test_football_config_checks_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("FootballConfig", field, shown):
        arena.FootballConfig(**kwargs)


def _changed(preset, default) -> set[str]:
    return {f.name for f in dataclasses.fields(default)
            if getattr(preset, f.name) != getattr(default, f.name)}


def test_the_named_presets_are_the_literal_ones_and_the_calibrations_choices():
    # 'literal' is the published body and gait; 'calibrated' changes only what the
    # calibration chose (its chain of choices is checked against the cached stages elsewhere)
    assert walker.walker_config("literal") == walker.WalkerConfig()
    assert gait.gait_parameters("literal") == gait.GaitParameters()
    assert _changed(walker.walker_config("calibrated"), walker.WalkerConfig()) == {
        "foot_scale", "servo_gain", "timestep"}
    assert _changed(gait.gait_parameters("calibrated"), gait.GaitParameters()) == {
        "step_scale", "sagittal_scale", "lateral_scale", "lateral_hip_pitch_offset"}
    with pytest.raises(ValueError, match=r"unknown walker variant 'x'; expected one of "
                                         r"\['literal', 'calibrated'\]"):
        walker.walker_config("x")
    with pytest.raises(ValueError, match=r"unknown gait parameter set 'x'; expected one of "
                                         r"\['literal', 'calibrated'\]"):
        gait.gait_parameters("x")
