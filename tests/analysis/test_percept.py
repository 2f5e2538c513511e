"""Tests of the percept message (Fig. 1.2): our field's readings in the server's S-expressions."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import re  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from hrl.analysis import percept  # noqa: E402
from hrl.envs.field3d import walker  # noqa: E402
from hrl.envs.field3d.config import HumanoidFieldConfig  # noqa: E402
from hrl.envs.field3d.env import HumanoidField  # noqa: E402

#: A shortened message in the server's form (two joints, one flag), as the thesis's Fig. 1.2.
SERVER_EXCERPT = """(
(time (now 131.15)) (GS (t 0.00) (pm BeforeKickOff))
(GYR (n torso) (rt -43.86 -15.00 39.54))
(See (G1L (pol 2.93 -135.07 -10.50)) (B (pol 5.65 -55.57 20.83)))
(HJ (n hj1) (ax -0.00)) (HJ (n rlj3) (ax 64.53))
(FRP (n rf) (c 0.03 0.08
-0.02) (f -15.73 -27.71 111.58))
)"""


@pytest.fixture(scope="module")
def walking():
    """A field after one forward option (2 s of walking), and its percept."""
    env = HumanoidField(seed=3, config=HumanoidFieldConfig())
    env.reset()
    env.step(0)
    return env, percept.read_field(env)


def test_perceptor_names_cover_every_joint_once():
    names = [n for n, _ in percept.PERCEPTOR_JOINTS]
    joints = [j for _, j in percept.PERCEPTOR_JOINTS]
    assert len(set(names)) == len(names) == 22
    assert sorted(joints) == sorted(walker.JOINT_NAMES)
    # the server's hip pitch is lj3 and its hip roll lj2 (Table 1.1: LEG2 pitch, LEG3 roll)
    assert dict(percept.PERCEPTOR_JOINTS)["llj3"] == "LLEG2"
    assert dict(percept.PERCEPTOR_JOINTS)["rlj2"] == "RLEG3"
    assert names[:4] == ["hj1", "hj2", "raj1", "raj2"] and names[-1] == "llj6"


def test_parse_reads_the_servers_form_and_skips_vision():
    p = percept.parse(SERVER_EXCERPT)
    assert p.time == 131.15 and p.game_time == 0.0 and p.play_mode == "BeforeKickOff"
    assert p.gyro == (-43.86, -15.00, 39.54)
    assert p.joints == {"hj1": -0.0, "rlj3": 64.53}
    assert p.feet == {"rf": ((0.03, 0.08, -0.02), (-15.73, -27.71, 111.58))}


def test_parse_rejects_broken_messages():
    with pytest.raises(ValueError):
        percept.parse("(time (now 1.0)) (GS (t 0) (pm X)")
    with pytest.raises(ValueError):
        percept.parse("(GYR (n torso) (rt 0 0 0))")


def test_message_parses_back_to_the_states_values(walking):
    env, p = walking
    model, data = env.physics.model.ptr, env.physics.data.ptr
    for width in (None, 80):
        q = percept.parse(percept.message(p, width=width))
        assert q.time == pytest.approx(env.sim_time, abs=0.005)
        assert env.sim_time == pytest.approx(2.0)
        assert q.play_mode == "BeforeKickOff"
        angles = np.rad2deg(data.qpos[walker.joint_qpos_indices(model)])
        np.testing.assert_allclose(percept.joint_angles_deg(q), angles, atol=0.005 + 1e-9)
        # the free joint's angular velocity is in the torso's own frame: the gyroscope's
        root = walker.root_qpos_index(model)
        dof = model.jnt_dofadr[np.flatnonzero(model.jnt_qposadr == root)[0]]
        np.testing.assert_allclose(q.gyro, np.rad2deg(data.qvel[dof + 3:dof + 6]),
                                   atol=0.005 + 1e-9)
        assert set(q.feet) == set(p.feet)
        for name in p.feet:
            np.testing.assert_allclose(q.feet[name][1], p.feet[name][1], atol=0.005 + 1e-9)
    # walking moves the joints off the stance and turns the torso
    assert np.max(np.abs(p.gyro)) > 1.0


def test_message_laid_out_as_fig_1_2(walking):
    _, p = walking
    text = percept.message(p, width=80)
    lines = text.splitlines()
    assert lines[0] == "(" and lines[-1] == ")"
    assert lines[1].startswith("(time (now 2.00)) (GS (t 0.00) (pm BeforeKickOff))")
    assert lines[2].startswith("(GYR (n torso) (rt ")
    assert lines[3].startswith("(HJ (n hj1) (ax ")
    assert max(len(line) for line in lines) <= 80
    assert len(re.findall(r"\(HJ\s", text)) == 22
    one_line = percept.message(p)
    assert "\n" not in one_line and percept.parse(one_line) == percept.parse(text)


def test_standing_feet_carry_the_robots_weight():
    env = HumanoidField(seed=0, config=HumanoidFieldConfig())
    env.reset()
    p = percept.read_field(env)
    model = env.physics.model.ptr
    weight = model.body_mass[model.body("nao/torso").id:].sum() * 9.81
    assert weight == pytest.approx(walker.TOTAL_MASS * 9.81, rel=0.01)
    assert set(p.feet) == {"lf", "rf"}
    # standing still and symmetric: the vertical forces add up to the weight, half on each foot
    assert sum(f[2] for _, f in p.feet.values()) == pytest.approx(weight, rel=0.02)
    for c, f in p.feet.values():
        assert f[2] == pytest.approx(weight / 2, rel=0.05)
        # the point lies on the sole, inside the box (calibrated soles 0.104 × 0.208 m)
        assert abs(c[0]) <= 0.052 and abs(c[1]) <= 0.104
        assert c[2] == pytest.approx(-0.015, abs=1e-3)
    assert np.max(np.abs(p.gyro)) < 2.0


def test_foot_in_the_air_sends_no_frp():
    env = HumanoidField(seed=0, config=HumanoidFieldConfig())
    env.reset()
    model, data = env.physics.model.ptr, env.physics.data.ptr
    data.qpos[walker.root_qpos_index(model) + 2] += 0.5  # lift the robot off the floor
    mujoco.mj_forward(model, data)
    p = percept.read_field(env)
    assert p.feet == {}
    assert "FRP" not in percept.message(p)
