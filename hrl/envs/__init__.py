"""Environments: the 2D two-room world and (with the ``3d`` extra) the humanoid field."""

from hrl.envs.two_room import TwoRoom, TwoRoomConfig

__all__ = ["HumanoidField", "TwoRoom", "TwoRoomConfig"]


def __getattr__(name):
    # The humanoid field needs MuJoCo and dm-control (the ``3d`` extra): import it on first use.
    if name == "HumanoidField":
        from hrl.envs.field3d import HumanoidField

        return HumanoidField
    raise AttributeError(f"module 'hrl.envs' has no attribute {name!r}")
