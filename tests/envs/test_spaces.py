"""Options and discovery in a space the environment maps states into (the humanoid field)."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from hrl.core.agent import AgentParams
from hrl.core.discovery import Discovery, DiscoveryParams
from hrl.core.options import Subgoal, SubgoalOption
from hrl.engine import disk, seedfiles
from hrl.envs.field3d import geometry
from hrl.envs.field3d.config import HumanoidFieldConfig
from hrl.envs.two_room import TwoRoomConfig
from hrl.jobs.learning import Experiment
from hrl.registry import FIELD3D_HEDGER, get, to_door_3d

FIELD = geometry.FieldConfig()
CONFIG = HumanoidFieldConfig()


def poses(n, seed=0):
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(0, 5, n), rng.uniform(0, 5, n),
                            rng.uniform(-np.pi, np.pi, n)])


def test_field_pose_inverts_field_state():
    p = poses(200)
    states = np.array([geometry.field_state(FIELD, *q) for q in p])
    np.testing.assert_allclose(geometry.field_pose(FIELD, states), p, atol=1e-12)
    np.testing.assert_allclose(geometry.field_pose(FIELD, states[3]), p[3], atol=1e-12)


def test_field_pose_by_hand():
    # standing at the field's centre facing +y: f1 = (-2.5, 2.5), f2 = (2.5, 2.5)
    np.testing.assert_allclose(geometry.field_pose(FIELD, [-2.5, 2.5, 2.5, 2.5]), [2.5, 2.5, 0.0],
                               atol=1e-15)
    # at (1, 1) facing -x (heading +90 deg), +y is to the right: f1 = (0, 5) is 4 m to the
    # right and 1 m ahead, f2 = (5, 5) 4 m to the right and 4 m behind
    np.testing.assert_allclose(geometry.field_pose(FIELD, [4.0, 1.0, 4.0, -4.0]),
                               [1.0, 1.0, math.pi / 2], atol=1e-12)


def test_spaces_and_their_descriptions():
    p = poses(5, seed=1)
    states = np.array([geometry.field_state(FIELD, *q) for q in p])
    np.testing.assert_allclose(geometry.to_space(FIELD, "field", states), p[:, :2], atol=1e-12)
    pose = geometry.to_space(FIELD, "pose", states)
    np.testing.assert_allclose(pose[:, 2:], np.column_stack([np.cos(p[:, 2]), np.sin(p[:, 2])]),
                               atol=1e-12)
    for space, points in (("state", states), ("pose", pose)):
        d = geometry.describe(FIELD, space, points)
        np.testing.assert_allclose(np.column_stack([d["f1x"], d["f1y"], d["f2x"], d["f2y"]]),
                                   states, atol=1e-12)
        np.testing.assert_allclose(d["heading_deg"], np.degrees(p[:, 2]), atol=1e-9)
    assert list(geometry.describe(FIELD, "field", p[:, :2])) == ["x", "y"]
    assert geometry.describe(FIELD, "state", np.zeros((0, 4)))["x"].shape == (0,)
    with pytest.raises(ValueError, match="'corners'.*state, field, pose"):
        CONFIG.project("corners")
    with pytest.raises(ValueError, match="'field'.*only 'state'"):
        TwoRoomConfig().project("field")


def test_the_goal_state_is_the_goal_corner_facing_up():
    assert CONFIG.goal == (-5.0, 0.0, 0.0, 0.0)


def test_to_door_3d_is_table_3_2():
    option = Subgoal(to_door_3d(), 4, FIELD3D_HEDGER, AgentParams(), np.random.default_rng(0),
                     4, CONFIG.project("field"))
    assert option.learner.q.state_dim == 4   # its policy learns over the 4D states

    def state(x, y, heading):
        return geometry.field_state(FIELD, x, y, heading)

    for x, y, h in poses(100, seed=2):
        s = state(x, y, h)
        # I: nearer the upper-left corner f1 than the upper-right f2, whatever the heading
        assert option.available(s) == (np.hypot(*s[:2]) < np.hypot(*s[2:]))
        expected = math.exp(-((x - 2.5) ** 2 + (y - 2.5) ** 2) / 2.5 ** 2) if x < 2.5 else 1.0
        assert option.termination(s) == pytest.approx(expected, rel=1e-9)
    # at the doorway β = 1 whatever the heading; 1 m before it exp(-1/6.25)
    assert option.termination(state(2.4999, 2.5, 2.0)) == pytest.approx(1.0, abs=1e-8)
    assert option.termination(state(1.5, 2.5, -1.0)) == pytest.approx(math.exp(-0.16))


def test_an_option_in_a_space_needs_its_map():
    with pytest.raises(ValueError, match="space 'field'"):
        Subgoal(to_door_3d(), 4, FIELD3D_HEDGER, AgentParams(), None, 4)
    spec = SubgoalOption("s", (0.0, 0.0), ((None, None), (None, None)))
    with pytest.raises(ValueError, match="space 'state'"):
        Subgoal(spec, 4, FIELD3D_HEDGER, AgentParams(), None, 2, CONFIG.project("field"))


def test_experiments_refuse_a_space_their_world_lacks():
    with pytest.raises(ValueError, match="'pose'.*only 'state'"):
        Experiment(name="x", description="x", env=TwoRoomConfig(),
                   discovery=DiscoveryParams(space="pose"))
    with pytest.raises(ValueError, match="'corners'"):
        Experiment(name="x", description="x", env=CONFIG,
                   options=(dataclasses.replace(to_door_3d(), space="corners"),))


def test_discovery_in_the_field_space_makes_options_over_the_states():
    d = Discovery(DiscoveryParams(h=2.5, space="field", zeta_filter=False, theta_rho=0.5),
                  CONFIG.goal, 4, FIELD3D_HEDGER, AgentParams(), CONFIG.project("field"))
    np.testing.assert_allclose(d.goal, [5.0, 5.0], atol=1e-12)
    made = []
    for path in ([(1.0, 1.0, 0.3), (2.0, 2.5, -0.2), (4.0, 4.0, 0.1)],
                 [(1.0, 4.0, 2.0), (2.0, 2.5, 1.0), (4.2, 4.2, 0.0)]):
        states = np.array([geometry.field_state(FIELD, *q) for q in path])
        made = d.after_run(states, np.zeros(2, dtype=int), np.array([0.0, 1000.0]), True, 0.99)
    assert d.concepts.shape[1] == 2            # concepts are field positions
    assert np.isclose(d.concepts, [4.2, 4.2]).all(axis=1).any()
    # the position both runs passed, whatever the heading, becomes the sub-goal
    assert len(made) == 1
    np.testing.assert_allclose(made[0], [2.0, 2.5], atol=1e-9)
    option = d.new_options[0]
    assert option.spec.space == "field" and option.learner.q.state_dim == 4
    assert len(option.learner.q) == 2          # taught one step of each run, in 4D states
    assert option.available(geometry.field_state(FIELD, 1.0, 3.0, -2.0))  # I: x = 1, 1 <= y <= 4
    assert not option.available(geometry.field_state(FIELD, 3.0, 3.0, 0.0))


def test_the_3d_experiments_are_the_thesiss():
    flat = get("3d-flat")
    assert flat.env == CONFIG and flat.hedger == FIELD3D_HEDGER and flat.runs == 100
    assert CONFIG.time_limit == 3600.0
    assert get("3d-option-uninit").options == (to_door_3d(),)
    assert to_door_3d().pretrain_runs == 0     # learned during the task (§3.3.2)
    filt = get("3d-discovery-filter").discovery
    assert (filt.lam, filt.theta_rho, filt.theta_zeta, filt.zeta_filter) == (0.7, 2.0, 2.0, True)
    assert filt.h == 2.5 and filt.space == "state"
    assert get("3d-discovery-pose").discovery == dataclasses.replace(filt, space="pose")


def test_derived_subgoal_table_names_its_columns(tmp_path):
    disk.write_npz(disk.seed_path(tmp_path, 3), subgoals=np.array([[7.0, 1.5, -2.0]]),
                    subgoals_columns=np.array(["x", "heading_deg"]))
    assert seedfiles.derived_tables(tmp_path, [3]) == {
        "subgoals.csv": "seed,run,x,heading_deg\n3,7,1.5,-2.0\n"}


def test_the_2d_world_describes_its_points_as_positions():
    d = TwoRoomConfig().describe("state", np.array([[1.0, 2.0], [3.0, 4.0]]))
    assert list(d) == ["x", "y"] and d["x"].tolist() == [1.0, 3.0] and d["y"].tolist() == [2.0, 4.0]
    with pytest.raises(ValueError, match="only 'state'"):
        TwoRoomConfig().describe("pose", np.zeros((1, 2)))


def test_fig_4_9_draws_each_subgoal_facing_its_heading():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.quiver import Quiver

    from hrl.analysis import figures
    points = pd.DataFrame({"x": [1.0, 3.0], "y": [2.0, 4.0], "heading_deg": [0.0, 90.0]})
    fig = figures.field_subgoal_map(FIELD, {"a": points, "b": points.iloc[:0]}, arrow=0.5)
    ax = fig.axes[0]
    quiver = next(c for c in ax.collections if isinstance(c, Quiver))
    # heading 0 faces +y; heading 90 degrees (counter-clockwise) faces -x
    np.testing.assert_allclose(quiver.U, [0.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(quiver.V, [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(quiver.get_offsets(), [[1.0, 2.0], [3.0, 4.0]])
    assert ax.get_title() == "a" and len(fig.axes) == 2
    assert ax.get_xlim() == (-0.3, 5.3)


def test_the_humanoids_paths_are_drawn_from_their_poses():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.quiver import Quiver

    from hrl.analysis import figures
    pose = np.array([[1.0, 1.0, 0.0], [1.5, 2.0, 0.1], [2.0, 3.0, -np.pi / 2]])
    fig = figures.field_paths(FIELD, {"run 0": pose}, arrow=1.0)
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_xydata(), pose[:, :2])
    quiver = next(c for c in ax.collections if isinstance(c, Quiver))
    # the start faces +y; the end, turned -90 degrees (clockwise), faces +x
    np.testing.assert_allclose(quiver.U, [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(quiver.V, [1.0, 0.0], atol=1e-12)


NAN, INF = float("nan"), float("inf")



@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(size=NAN), "size", "nan"), (dict(size=INF), "size", "inf"),
    (dict(size=0.0), "size", "0.0"),
    (dict(wall_height=NAN), "wall_height", "nan"), (dict(wall_height=0.0), "wall_height", "0.0"),
    (dict(wall_thickness=NAN), "wall_thickness", "nan"),
    (dict(wall_thickness=0.0), "wall_thickness", "0.0"),
    (dict(wall_thickness=3.4), "wall_thickness", "3.4"),  # leaves the start area no width
    (dict(start_margin=NAN), "start_margin", "nan"),
    (dict(start_margin=-0.1), "start_margin", "-0.1"),
    (dict(start_margin=1.25), "start_margin", "1.25"),
    (dict(goal_radius=NAN), "goal_radius", "nan"), (dict(goal_radius=INF), "goal_radius", "inf"),
    (dict(goal_radius=0.0), "goal_radius", "0.0"), (dict(goal_radius=2.6), "goal_radius", "2.6"),
    (dict(goal_radius="2"), "goal_radius", "'2'"),
])
def test_field_config_checks_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("FieldConfig", field, shown):
        geometry.FieldConfig(**kwargs)


@pytest.mark.parametrize("kwargs,field,shown", [
    (dict(time_limit=NAN), "time_limit", "nan"), (dict(time_limit=INF), "time_limit", "inf"),
    (dict(time_limit=0.0), "time_limit", "0.0"), (dict(time_limit="3600"), "time_limit", "'3600'"),
    (dict(fall_tilt_deg=NAN), "fall_tilt_deg", "nan"),
    (dict(fall_tilt_deg=0.0), "fall_tilt_deg", "0.0"),
    (dict(fall_tilt_deg=180.0), "fall_tilt_deg", "180.0"),
    (dict(fall_tilt_deg=True), "fall_tilt_deg", "True"),
    (dict(variant="thesis"), "variant", "'thesis'"),
    (dict(standup_motions=None), "standup_motions", "None"),
    (dict(field=None), "field", "None"),
])
def test_humanoid_field_config_checks_every_field(kwargs, field, shown, raises_naming):
    with raises_naming("HumanoidFieldConfig", field, shown):
        HumanoidFieldConfig(**kwargs)
