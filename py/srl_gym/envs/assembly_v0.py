"""``srl_gym/Assembly-v0``: stages 1-8 of the SRL tube-installation task (see :class:`AssemblyEnv`)."""

from __future__ import annotations

from srl_gym.envs import _spec
from srl_gym.envs.base import SrlEnv
from srl_gym.envs.time_limit import TimedEntryPoint

#: The time limit in simulated seconds (4000 steps at the default ``frame_skip`` 10).
EPISODE_SECONDS = 80.0


class AssemblyEnv(SrlEnv):
    TASK = "assembly"
    EPISODE_SECONDS = EPISODE_SECONDS


AssemblyEnv.__doc__ = f"""``srl_gym/Assembly-v0``: stages 1-8 of the SRL tube-installation task.

    ## Description

    The whole task of the original study: a worker wearing two Kinova Gen3 arms on a backpack
    squats (1), grasps a 2.5 m tube with the right hand while the main (right) arm grasps it 1 m behind
    the hand (2), stands (3), raises it above the head (4), passes it to the left hand (5) and carries it
    to the assembling position by the shoulder (6), the main arm tracing the carrying hand so the tube
    stays level (same y and z, 1 m behind along x); then the secondary (left) arm grasps the front part
    (7) and holds while the worker releases it and begins the installation (8). The worker follows a
    scripted, randomised motion; the agent drives both arms.
{_spec.ACTION_SPACE}{_spec.OBSERVATION_SPACE}{_spec.REWARDS}
    ## Starting State

    Stage 1 (squat): the worker standing, both arms in their folded home pose, grippers open, the tube
    on the floor beside the right hand. With ``randomize`` the stage durations, squat depth, tube
    position, hand paths and tremor are drawn from the core's per-episode RNG seeded by ``reset(seed)``.
    ``options={{"stage": k}}`` starts at stage k in a physically consistent state (tube held as the
    expert would hold it by then).

    ## Episode End

    Terminates on success: the end of stage 8 with the tube held by the secondary gripper.
{_spec.EPISODE_END_COMMON}
    Time limit: {EPISODE_SECONDS:g} s of simulated time, i.e. 4000 steps at ``frame_skip`` 10
    (the step limit follows ``frame_skip``; ``time_limit`` changes it, see Episode End).
{_spec.ARGUMENTS}
    ## Version History

    - v0: initial version (Rust core ``srl-env-core`` 0.1).
    """

#: The registered entry point: ``AssemblyEnv(**kwargs)`` within its time limit (``time_limit`` keyword).
entry_point = TimedEntryPoint(AssemblyEnv)
