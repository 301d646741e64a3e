"""``srl_gym/Secure-v0``: stages 7-8 of the SRL tube-installation task (see :class:`SecureEnv`)."""

from __future__ import annotations

from srl_gym.envs import _spec
from srl_gym.envs.base import SrlEnv
from srl_gym.envs.time_limit import TimedEntryPoint

#: The time limit in simulated seconds (600 steps at the default ``frame_skip`` 10).
EPISODE_SECONDS = 12.0


class SecureEnv(SrlEnv):
    TASK = "secure"
    EPISODE_SECONDS = EPISODE_SECONDS


SecureEnv.__doc__ = f"""``srl_gym/Secure-v0``: stages 7-8 of the SRL tube-installation task.

    ## Description

    Stages 7-8 of the assembly task: the worker holds the raised tube by his shoulder with the left
    hand and the main arm; the secondary (left) arm must reach and grasp its front part, then hold it
    while the worker releases it and begins the installation.
{_spec.ACTION_SPACE}{_spec.OBSERVATION_SPACE}{_spec.REWARDS}
    ## Starting State

    Stage 7 (secure) with the tube raised, held by the worker's left hand and the main gripper; the
    secondary arm at home, gripper open.

    ## Episode End

    Terminates on success: the end of stage 8 with the secondary gripper holding.
{_spec.EPISODE_END_COMMON}
    Time limit: {EPISODE_SECONDS:g} s of simulated time, i.e. 600 steps at ``frame_skip`` 10
    (the step limit follows ``frame_skip``; ``time_limit`` changes it, see Episode End).
{_spec.ARGUMENTS}
    ## Version History

    - v0: initial version (Rust core ``srl-env-core`` 0.1).
    """

#: The registered entry point: ``SecureEnv(**kwargs)`` within its time limit (``time_limit`` keyword).
entry_point = TimedEntryPoint(SecureEnv)
