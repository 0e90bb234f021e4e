"""Gymnasium environments over the batch of simulators: ``DrillStringEnv`` (one string) and
``DrillStringVectorEnv`` (many in one compiled call per step), registered on import as
``drillstring_ros/StickSlip-v0`` (docs/envs.md)."""

from gymnasium.envs.registration import register, registry

from drillstring_ros.envs.single import DrillStringEnv
from drillstring_ros.envs.vector import DrillStringVectorEnv

ENV_ID = 'drillstring_ros/StickSlip-v0'

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point='drillstring_ros.envs.single:DrillStringEnv',
        vector_entry_point='drillstring_ros.envs.vector:DrillStringVectorEnv',
    )

__all__ = ['ENV_ID', 'DrillStringEnv', 'DrillStringVectorEnv']
