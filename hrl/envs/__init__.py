"""Environments, simulators only.

The 2D two-room world (:mod:`hrl.envs.two_room`) and the humanoid field
(:mod:`hrl.envs.field3d`: its config imports without MuJoCo, the simulation needs the ``3d``
extra).
"""
