"""Environments: the 2D two-room world and (with the ``3d`` extra) the humanoid field."""

from hrl.envs.two_room import TwoRoom, TwoRoomConfig

__all__ = ["TwoRoom", "TwoRoomConfig"]
