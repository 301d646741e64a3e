"""``srl_gym/Trace-v0``: stages 3-6 of the SRL tube-installation task (see :class:`TraceEnv`)."""

from __future__ import annotations

from srl_gym.envs import _spec
from srl_gym.envs.base import SrlEnv
from srl_gym.envs.time_limit import TimedEntryPoint

#: The time limit in simulated seconds (1800 steps at the default ``frame_skip`` 10).
EPISODE_SECONDS = 36.0


class TraceEnv(SrlEnv):
    TASK = "trace"
    EPISODE_SECONDS = EPISODE_SECONDS


TraceEnv.__doc__ = f"""``srl_gym/Trace-v0``: stages 3-6 of the SRL tube-installation task.

    ## Description

    Stages 3-6 of the assembly task: the main (right) arm holds the tube together with the worker
    and must trace his carrying hand - same y and z, 1 m behind along x - while he stands up, raises the
    tube above his head, passes it to the left hand and carries it to the assembling position.
{_spec.ACTION_SPACE}{_spec.OBSERVATION_SPACE}{_spec.REWARDS}
    ## Starting State

    Stage 3 (stand) with the tube held by the worker's right hand and the main gripper; the worker's
    motion (durations, hand paths, tremor) randomised from the reset seed (``randomize``).

    ## Episode End

    Terminates on success: the end of stage 6 with the main gripper still holding.
{_spec.EPISODE_END_COMMON}
    Time limit: {EPISODE_SECONDS:g} s of simulated time, i.e. 1800 steps at ``frame_skip`` 10
    (the step limit follows ``frame_skip``; ``time_limit`` changes it, see Episode End).
{_spec.ARGUMENTS}
    ## Version History

    - v0: initial version (Rust core ``srl-env-core`` 0.1).
    """

#: The registered entry point: ``TraceEnv(**kwargs)`` within its time limit (``time_limit`` keyword).
entry_point = TimedEntryPoint(TraceEnv)
