"""The percept message of thesis §1.3.3 (Fig. 1.2): what our field would send to an agent.

The RoboCup server sends each agent, every cycle, a text message of S-expressions: the time, the
game state (game time and play mode), the torso's gyroscope rate, every joint's angle and, for each
foot touching something, the force resistance perceptor's point and force. :func:`read` takes
these readings off a MuJoCo state of the walker, :func:`message` writes them in the server's form
and :func:`parse` reads such a message back (the server's own, vision included, or ours).

Our field has no referee, goals, flags or ball, so its play mode stays ``BeforeKickOff`` with the
game clock at 0 and the message has no ``See`` part (the field task's state, the two corners in the
torso's frame, is computed from the torso's pose instead; :mod:`hrl.envs.field3d.task`).

Units and frames are the server's: angles in degrees, rates in degrees per second, the gyroscope
in the torso's frame (x right, y forward, z up), a foot's point in metres from the centre of its
sole box and its force in newtons, the force the foot receives, both in the foot's frame.
"""

from __future__ import annotations

import dataclasses
import re
import textwrap

import mujoco
import numpy as np

from hrl.envs.field3d import walker

#: The joint perceptors' names in the server's message order, with our joint (Table 1.1's name).
#: The server numbers a leg's hip pitch 3 and its hip roll 2 (the thesis's Fig. 1.2: llj3 ≈ 60°,
#: the stance's hip pitch; llj2 = 0), where Table 1.1 numbers them the other way round.
PERCEPTOR_JOINTS: tuple[tuple[str, str], ...] = (
    ("hj1", "HEAD1"), ("hj2", "HEAD2"),
    *((f"raj{k}", f"RARM{k}") for k in range(1, 5)),
    *((f"laj{k}", f"LARM{k}") for k in range(1, 5)),
    *((f"{s}lj{k}", f"{s.upper()}LEG{(1, 3, 2, 4, 5, 6)[k - 1]}") for s in "rl"
      for k in range(1, 7)),
)
#: The force resistance perceptors: name in the message and the foot's sole box.
FEET: tuple[tuple[str, str], ...] = (("lf", "Lfoot_geom"), ("rf", "Rfoot_geom"))
#: The play mode of a field with no game.
PLAY_MODE = "BeforeKickOff"


@dataclasses.dataclass(frozen=True)
class Percept:
    """One message's readings."""

    time: float
    """Simulated time (s): ``(time (now …))``."""
    game_time: float
    """The game clock (s): ``(GS (t …))``."""
    play_mode: str
    """``(GS (pm …))``."""
    gyro: tuple[float, float, float]
    """The torso's angular velocity (deg/s) about its x, y, z axes: ``(GYR (n torso) (rt …))``."""
    joints: dict[str, float]
    """Joint angle (deg) per perceptor name, in message order: ``(HJ (n …) (ax …))``."""
    feet: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]]
    """Per foot in contact, (point (m), force (N)): ``(FRP (n lf) (c …) (f …))``."""


def read(model: mujoco.MjModel, data: mujoco.MjData, time: float, game_time: float = 0.0,
         play_mode: str = PLAY_MODE, prefix: str = "nao/") -> Percept:
    """The readings of the walker in ``data`` (after ``mj_forward``, so contacts are current).

    Args:
        model: a model holding the walker under ``prefix``.
        data: its state; only read.
        time: the time to report (the field's :attr:`~hrl.envs.field3d.env.HumanoidField.sim_time`).
        game_time: the game clock to report.
        play_mode: the play mode to report.
        prefix: the walker's name prefix in ``model``.
    """
    torso = model.body(prefix + "torso").id
    velocity = np.empty(6)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, torso, velocity, 1)
    gyro = tuple(float(v) for v in np.rad2deg(velocity[:3]))
    joints = {name: float(np.rad2deg(data.qpos[model.joint(prefix + joint).qposadr[0]]))
              for name, joint in PERCEPTOR_JOINTS}
    feet = {}
    for name, geom in FEET:
        reading = _foot_reading(model, data, model.geom(prefix + geom).id)
        if reading is not None:
            feet[name] = reading
    return Percept(time=float(time), game_time=float(game_time), play_mode=play_mode,
                   gyro=gyro, joints=joints, feet=feet)


def read_field(env) -> Percept:
    """The readings of a :class:`~hrl.envs.field3d.env.HumanoidField` at its current state."""
    return read(env.physics.model.ptr, env.physics.data.ptr, env.sim_time)


def _foot_reading(model, data, geom: int):
    """(point, force) in the sole box's frame summed over the box's contacts; None if none."""
    total = np.zeros(3)
    moment = np.zeros(3)
    weight = 0.0
    frame6 = np.empty(6)
    for i in range(data.ncon):
        contact = data.contact[i]
        if geom not in (contact.geom1, contact.geom2):
            continue
        mujoco.mj_contactForce(model, data, i, frame6)
        # The contact frame's rows are the normal (from geom1 to geom2) and two tangents; the
        # force is the one geom1 exerts on geom2.
        force = contact.frame.reshape(3, 3).T @ frame6[:3]
        if contact.geom1 == geom:
            force = -force
        total += force
        moment += frame6[0] * contact.pos
        weight += frame6[0]
    if weight <= 0:
        return None
    rotation = data.geom_xmat[geom].reshape(3, 3)
    point = (moment / weight - data.geom_xpos[geom]) @ rotation
    return (tuple(float(v) for v in point), tuple(float(v) for v in total @ rotation))


def _numbers(values) -> str:
    return " ".join(f"{v:.2f}" for v in values)


def expressions(p: Percept) -> list[str]:
    """The message's S-expressions in the server's order, each as text."""
    out = [f"(time (now {p.time:.2f}))", f"(GS (t {p.game_time:.2f}) (pm {p.play_mode}))",
           f"(GYR (n torso) (rt {_numbers(p.gyro)}))"]
    out += [f"(HJ (n {name}) (ax {angle:.2f}))" for name, angle in p.joints.items()]
    out += [f"(FRP (n {name}) (c {_numbers(c)}) (f {_numbers(f)}))"
            for name, (c, f) in p.feet.items()]
    return out


def message(p: Percept, width: int | None = None) -> str:
    """The message as the server sends it, on one line, or laid out as Fig. 1.2 prints it.

    Given ``width``, the clock and game state, the gyroscope, the joints and the feet each start a
    line, wrapped at ``width`` characters, inside a pair of parentheses.
    """
    parts = expressions(p)
    if width is None:
        return "(" + " ".join(parts) + ")"
    n_joints = len(p.joints)
    groups = [parts[:2], parts[2:3], parts[3:3 + n_joints], parts[3 + n_joints:]]
    lines = ["("]
    for group in groups:
        if group:
            lines += textwrap.wrap(" ".join(group), width=width, break_long_words=False,
                                   break_on_hyphens=False)
    return "\n".join(lines + [")"])


_TOKEN = re.compile(r"\(|\)|[^\s()]+")


def _tree(text: str) -> list:
    """The nested lists of an S-expression text (atoms as strings)."""
    stack: list[list] = [[]]
    for token in _TOKEN.findall(text):
        if token == "(":
            stack.append([])
        elif token == ")":
            if len(stack) == 1:
                raise ValueError("unbalanced ')' in the message")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token)
    if len(stack) != 1:
        raise ValueError("unbalanced '(' in the message")
    return stack[0]


def _fields(expression: list) -> dict[str, list[str]]:
    """``(NAME (key v …) (key v …))`` as {key: [v, …]} (the NAME itself left out)."""
    return {item[0]: item[1:] for item in expression[1:] if isinstance(item, list) and item}


def parse(text: str) -> Percept:
    """The readings of a message (ours, or the server's: parts we do not model are skipped).

    Raises:
        ValueError: if the text is not balanced S-expressions or lacks the time or game state.
    """
    tree = _tree(text)
    items = tree[0] if len(tree) == 1 and tree[0] and isinstance(tree[0][0], list) else tree
    time = game_time = None
    play_mode, gyro = "", (0.0, 0.0, 0.0)
    joints: dict[str, float] = {}
    feet: dict = {}
    for expression in items:
        if not isinstance(expression, list) or not expression:
            raise ValueError(f"expected an S-expression, got {expression!r}")
        head, fields = expression[0], _fields(expression)
        if head == "time":
            time = float(fields["now"][0])
        elif head == "GS":
            game_time, play_mode = float(fields["t"][0]), fields["pm"][0]
        elif head == "GYR":
            gyro = tuple(float(v) for v in fields["rt"])
        elif head == "HJ":
            joints[fields["n"][0]] = float(fields["ax"][0])
        elif head == "FRP":
            feet[fields["n"][0]] = (tuple(float(v) for v in fields["c"]),
                                    tuple(float(v) for v in fields["f"]))
    if time is None or game_time is None:
        raise ValueError("the message has no (time …) or no (GS …)")
    return Percept(time=time, game_time=game_time, play_mode=play_mode, gyro=gyro,
                   joints=joints, feet=feet)


def joint_angles_deg(p: Percept) -> np.ndarray:
    """The 22 joint angles (deg) of a percept in Table 1.1's order (our joint names)."""
    by_joint = {joint: p.joints[name] for name, joint in PERCEPTOR_JOINTS}
    return np.array([by_joint[name] for name in walker.JOINT_NAMES])
