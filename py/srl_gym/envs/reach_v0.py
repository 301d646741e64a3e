"""``srl_gym/Reach-v0``: stage 2 of the SRL tube-installation task (see :class:`ReachEnv`)."""

from __future__ import annotations

from srl_gym.envs import _spec
from srl_gym.envs.base import SrlEnv
from srl_gym.envs.time_limit import TimedEntryPoint

#: The time limit in simulated seconds (600 steps at the default ``frame_skip`` 10).
EPISODE_SECONDS = 12.0


class ReachEnv(SrlEnv):
    TASK = "reach"
    EPISODE_SECONDS = EPISODE_SECONDS


ReachEnv.__doc__ = f"""``srl_gym/Reach-v0``: stage 2 of the SRL tube-installation task.

    ## Description

    Stage 2 of the assembly task: the main (right) arm must reach and grasp the tube on the floor
    beside the squatting worker, 1 m behind his right hand along the tube, without touching him. The
    secondary arm should stay still.
{_spec.ACTION_SPACE}{_spec.OBSERVATION_SPACE}{_spec.REWARDS}
    ## Starting State

    Stage 2 (grasp) with the worker squatting and the tube on the floor, both arms at home, grippers
    open; tube position, squat depth and timing randomised from the reset seed (``randomize``).

    ## Episode End

    Terminates on success: the main gripper holds the tube at the end of stage 2.
{_spec.EPISODE_END_COMMON}
    Time limit: {EPISODE_SECONDS:g} s of simulated time, i.e. 600 steps at ``frame_skip`` 10
    (the step limit follows ``frame_skip``; ``time_limit`` changes it, see Episode End).
{_spec.ARGUMENTS}
    ## Version History

    - v0: initial version (Rust core ``srl-env-core`` 0.1).
    """

#: The registered entry point: ``ReachEnv(**kwargs)`` within its time limit (``time_limit`` keyword).
entry_point = TimedEntryPoint(ReachEnv)
