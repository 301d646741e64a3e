# ruff: noqa: E501  (the observation table is generated from the core layout and is wider than 110)
"""Specification sections shared by every SRL Gym env id (composed into each env's docstring).

The observation table below is the Rust core's layout (``env.unwrapped.observation_layout``,
``env.unwrapped.observation_docs``); ``tests/test_env_api.py`` checks that it is up to date. The info
table is built from the core's ``INFO_FIELDS``.
"""

import textwrap

from srl_gym._core import INFO_FIELDS

ACTION_SPACE = """
    ## Action Space

    ``Box(-1, 1, (16,), float32)``: per arm 7 joint channels and 1 gripper channel (the original study's
    8 control channels per robot; in ``"ee_delta"`` the 7 are task-space channels, second table).
    Values outside [-1, 1] are clipped; a wrong shape or a NaN/inf raises ``InvalidInputError`` (a
    ``ValueError``) and changes nothing.

    ===  ==============================  =================================================================
    idx  channel                         meaning, by ``control_mode``
    ===  ==============================  =================================================================
    0-6  main (right) arm joints J1..J7  ``"joint_delta"`` (default): change of the joint target per step,
                                         × ``max_joint_delta`` (rad, default 0.05), tracked by the built-in
                                         cascade PID at physics rate; ``"joint_position"``: absolute target,
                                         [-1, 1] mapped onto the joint range (continuous joints: ±π rad);
                                         ``"torque"``: × torque limit (N·m; 39 for J1-J4, 9 for J5-J7)
    7    main gripper                    target opening: -1 open .. +1 closed
    8-14 secondary (left) arm J1..J7     as 0-6
    15   secondary gripper               as 7
    ===  ==============================  =================================================================

    ``control_mode="ee_delta"`` (task space, like robosuite's OSC deltas and ManiSkill's
    ``pd_ee_delta_pose``): per arm, channels × their maxima per env step, world axes, applied to the
    tool-centre-point (TCP) pose of the arm's current joint targets (a zero action holds exactly);
    differential IK (damped least squares, a null-space posture term away from the joint limits and the
    singular zero angles of J2/J4/J6) turns the goal into joint targets at physics rate, within the joint
    ranges and velocity limits, and the same cascade PID tracks them. A TCP that cannot follow is clamped.

    ===  ==============================  =================================================================
    idx  channel                         meaning in ``"ee_delta"``
    ===  ==============================  =================================================================
    0-2  main TCP translation x, y, z    × ``max_ee_delta[0]`` (m, default 0.02)
    3-5  main TCP rotation vector        axis × angle about world x, y, z, × ``max_ee_delta[1]`` (rad,
                                         default 0.06)
    6    main elbow swivel               null-space motion × ``max_ee_swivel`` (rad, default 0.04);
                                         + turns the elbow counter-clockwise about shoulder → wrist
    7    main gripper                    as above
    8-15 secondary arm                   as 0-7
    ===  ==============================  =================================================================
"""

OBSERVATION_SPACE = """
    ## Observation Space

    ``Box(-inf, inf, (136,), float32)``, world frame (x: the worker's facing direction, z up), SI units;
    rotations are the first two columns of the rotation matrix. Everything a controller needs and nothing
    hidden: the scripted expert acts on this vector alone. Slices by name: ``env.unwrapped.observation_layout``.

    =======  =========================  ==========================================================================
    slice    field                      meaning (units)
    =======  =========================  ==========================================================================
    0:8      main/q_sincos              sin, cos of the continuous joints J1, J3, J5, J7 (interleaved)
    8:11     main/q_limited             J2, J4, J6 positions (rad)
    11:18    main/qd                    joint velocities J1..J7 (rad/s)
    18:19    main/gripper               gripper state, 0 open .. 1 closed
    19:22    main/tool_pos              tool centre point position (world, m)
    22:28    main/tool_rot6             tool orientation: rotation-matrix columns x, y (world)
    28:35    main/joint_target          current joint targets of the built-in PID (rad, unwrapped)
    35:43    secondary/q_sincos         sin, cos of the continuous joints J1, J3, J5, J7 (interleaved)
    43:46    secondary/q_limited        J2, J4, J6 positions (rad)
    46:53    secondary/qd               joint velocities J1..J7 (rad/s)
    53:54    secondary/gripper          gripper state, 0 open .. 1 closed
    54:57    secondary/tool_pos         tool centre point position (world, m)
    57:63    secondary/tool_rot6        tool orientation: rotation-matrix columns x, y (world)
    63:70    secondary/joint_target     current joint targets of the built-in PID (rad, unwrapped)
    70:77    avatar/channels            lift (m), shoulder1, shoulder2, elbow right then left (rad)
    77:84    avatar/channel_velocities  their velocities (m/s, rad/s)
    84:90    avatar/hand_pos            right then left hand position (world, m)
    90:96    avatar/hand_vel            right then left hand velocity (world, m/s)
    96:99    tube/pos                   tube centre (world, m)
    99:105   tube/rot6                  tube orientation: columns x (the axis) and y
    105:108  tube/lin_vel               tube centre velocity (m/s)
    108:111  tube/ang_vel               tube angular velocity (rad/s)
    111:115  grasp/flags                right hand, left hand, main gripper, secondary gripper hold the tube (0/1)
    115:119  grasp/arcs                 their anchor on the tube axis, m from the centre (0 when not holding)
    119:127  stage/one_hot              current stage 1..8
    127:128  stage/progress             time in stage / nominal stage duration (clipped to 2)
    128:131  goal/main                  main arm sub-goal point (world, m): its grasp point or tracing target
    131:134  goal/secondary             secondary arm sub-goal point (world, m)
    134:136  goal/active                which arm's sub-goal is active (main, secondary)
    =======  =========================  ==========================================================================
"""


def _info_table() -> str:
    """``INFO_FIELDS`` as a reStructuredText table (the docs column wrapped)."""
    rows = [(name, dtype + (f" {shape}" if shape else ""), doc) for name, dtype, shape, doc in INFO_FIELDS]
    widths = [max(len(r[k]) for r in [*rows, ("key", "dtype (shape)", "")]) for k in range(2)]
    rule = "    " + "  ".join(["=" * widths[0], "=" * widths[1], "=" * 66])
    lines = [rule, f"    {'key':<{widths[0]}}  {'dtype (shape)':<{widths[1]}}  meaning", rule]
    for name, dtype, doc in rows:
        for k, part in enumerate(textwrap.wrap(doc, 66)):
            cells = (name, dtype) if k == 0 else ("", "")
            lines.append(f"    {cells[0]:<{widths[0]}}  {cells[1]:<{widths[1]}}  {part}")
    return "\n".join([*lines, rule])


REWARDS = f"""
    ## Rewards

    Staged and dense; the reward is the sum of these terms, each reported (already weighted) in
    ``info["reward_terms"]``. Weights are the ``reward_weights`` argument (defaults in brackets):

    - ``progress`` [10 per m]: decrease of the active arm's tool distance to its sub-goal (potential
      difference, while that arm does not hold the tube);
    - ``tracking`` [-5 per m]: y-z distance between the main gripper and the carrying hand (stages 3-6);
    - ``tilt`` [-0.5 per rad]: tube tilt once it is lifted;
    - ``effort`` [-0.01]: normalised effort ``mean((τ/τ_max)²)`` over the step;
    - ``contact`` [-1]: a robot–human contact during the step (also ``info["cost"] = 1``);
    - ``stage`` [+5]: each completed stage;
    - ``success`` [+50]: once, on completing the variant;
    - ``drop`` [-20]: once, when the robot loses the tube (dropped, a grasp lost, or the hand no longer
      traced).

    ## Info

    ``info`` has the same keys, dtypes and shapes at ``reset`` and at every step of every id
    (``srl_gym._core.INFO_FIELDS``). The vector envs hold one array per key (``(N,)``, ``str`` keys as
    object arrays, ``grasp_forces`` ``(N, 4, 3)``, ``reward_terms`` a dict of ``(N,)`` arrays), each
    with an all-``True`` ``_key`` mask; the SB3 adapter one such dict per env, plus SB3's
    ``terminal_observation`` and ``TimeLimit.truncated`` at an episode's end. A value that is not
    defined is a sentinel, never a missing key: ``failure`` and ``error`` are ``""``,
    ``tracking_error_yz`` is -1.0 (a distance is never negative; NaN would fail Gymnasium's
    ``check_env``, which compares infos with ``==``). At ``reset``: the state's ``stage``, ``stage_name``,
    ``min_human_distance`` and ``tracking_error_yz``; ``is_success`` False, ``cost`` 0.0, every
    ``reward_terms`` value 0.0, ``grasp_forces`` zero (no physics step yet), ``failure`` and ``error`` ``""``.

{_info_table()}
"""

ARGUMENTS = """
    ## Arguments

    ``gymnasium.make(id, **kwargs)``; a keyword left out keeps the Rust default. Unknown keywords raise
    ``UnknownArgumentError`` (both a ``TypeError`` and a ``ValueError``) listing the allowed ones; bad
    values raise ``InvalidOptionError`` (a ``ValueError``) naming the field and its allowed range.

    ======================  ===============  ===========================================================
    keyword                 default          meaning
    ======================  ===============  ===========================================================
    ``control_mode``        ``joint_delta``  ``"torque"``, ``"joint_delta"``, ``"joint_position"`` or
                                             ``"ee_delta"`` (see Action Space)
    ``frame_skip``          10               physics steps (dt = 2 ms) per env step
    ``randomize``           True             master switch of the per-episode randomisation
    ``randomization``       (see core)       dict: ``duration_spread`` 0.2, ``squat_depth`` [0.64, 0.70] m,
                                             ``tube_offset`` [0.03, 0.02] m, ``hand_path_spread`` 0.08
                                             rad, ``tremor`` 0.004 rad, ``enabled``
    ``reward_weights``      (see Rewards)    dict of the weights above
    ``terminate_on_contact``  True           end the episode on robot–human contact
    ``contact_margin``      0.0              distance (m) below which robot and human are in contact
    ``gravity_feedforward``  True            RNEA gravity feed-forward in the built-in PID
    ``max_joint_delta``     0.05             joint-target change per step at action 1 (rad)
    ``max_ee_delta``        (0.02, 0.06)     ``ee_delta``: (translation m, rotation rad) per step at 1
    ``max_ee_swivel``       0.04             ``ee_delta``: elbow swivel per step at 1 (rad)
    ``tube``                (see core)       dict: ``length`` 2.5 m, ``radius`` 0.02 m, ``mass`` 1.6 kg...
    ``perturbation``        ``"none"``       sensor noise, delays, disturbances, model mismatch: a preset
                                             (``"none"``, ``"mild"``, ``"harsh"``) or a dict of fields
                                             over one (``{"preset": "mild", "mocap_latency_steps": 2}``),
                                             drawn from the reset seed (docs/perturbations.md)
    ``compliance``          ``"none"``       admittance control of the carrying grippers in stages 3-6:
                                             ``"none"``, ``"admittance"`` or a dict of fields over it
                                             (``{"stiffness": 300.0}``; docs/compliance.md)
    ``render_mode``         None             ``"rgb_array"`` or ``"human"`` (Matplotlib window: the
                                             ``human`` extra, ``pip install "srl-gym[human]"``)
    ``width``, ``height``   480, 480         frame size (px)
    ``camera``              None             None (third-person view) or dict of ``distance`` (m),
                                             ``azimuth``, ``elevation``, ``fovy`` (deg), ``target`` (m)
    ``time_limit``          per id           truncation after this many seconds of simulated time
                                             (``None``: none); the steps follow ``frame_skip``
    ``max_episode_steps``   None             ``TimeLimit`` (``gymnasium.make``'s own argument): also
                                             truncate after this many steps (the first limit wins)
    ======================  ===============  ===========================================================

    ``env.unwrapped.config`` holds the complete configuration; ``get_state()`` / ``set_state(json)``
    snapshot and restore the whole simulation; ``metrics`` the episode's running measures.
"""

EPISODE_END_COMMON = """
    The episode terminates on success; on robot–human contact (``terminate_on_contact``); when the tube is
    dropped or the main gripper loses it after stage 2 (the secondary gripper in stage 8); when the main
    gripper no longer traces the carrying hand within ``tracing_tolerance`` (0.05 m) in stages 3-6; and when the
    simulation state becomes invalid (``info["error"]``, never a crash). It is truncated after the id's
    time limit in simulated seconds (``time_limit``; the entry point's ``DurationLimit`` wrapper, a
    ``TimeLimit`` reporting the step count in ``env.spec.max_episode_steps``) or a ``max_episode_steps``
    given to ``gymnasium.make``, whichever comes first; the unwrapped env has no limit of its own; the
    vector envs truncate inside the Rust batch at the same count. ``step`` after the end raises
    ``InvalidCallError``: call ``reset``.
"""
