"""The TensorDict keys of the contract between envs, rewards and algorithms (DESIGN.md), each
named once, as TorchRL's ``tensor_keys`` name a loss's: ``td.get(("next", EXTRINSIC_REWARD))``.

A key under ``"next"`` is the value after the step. TorchRL's own keys (``"next"``,
``"done"``, ``"terminated"``, ``"truncated"``) are TorchRL's, and an env's ``info`` entries
are named by its config's ``info_keys``. No imports: the task suite (``envs/``) reads it too.
"""

#: s_t, the full state: the policy's input
OBSERVATION = "observation"
#: s^ex_t, the extrinsic state: the object's own pose and velocity, world frame
OBJECT_STATE = "object_state"
#: a goal task's goal and the position that is measured against it
DESIRED_GOAL, ACHIEVED_GOAL = "desired_goal", "achieved_goal"
#: z, one-hot, fixed per episode (the skill primer); the policy and DIAYN read it
SKILL = "skill"

#: the policy's action, log pi(a|s), and its TanhNormal's parameters (the bounds read them)
ACTION, ACTION_LOG_PROB = "action", "action_log_prob"
LOC, SCALE = "loc", "scale"

#: ``("next", REWARD)``: what the algorithm optimizes, r^e + beta r^i (the env's r^e before a mix)
REWARD = "reward"
#: ``("next", EXTRINSIC_REWARD)``: the task reward r^e, the only reward evaluation reports
EXTRINSIC_REWARD = "extrinsic_reward"
#: ``("next", INTRINSIC_REWARD)``: r^i, normalized and weighted
INTRINSIC_REWARD = "intrinsic_reward"
#: ``("next", INTRINSIC, <name>)``: each intrinsic reward's raw value; ``<name>`` + NORM its
#: normalized one; ``W_ICM`` the adaptive ICM weight per step
INTRINSIC, NORM, W_ICM = "intrinsic", "_norm", "w_icm"
#: ``("next", EPISODE_REWARD)``: the extrinsic return so far (TorchRL's RewardSum)
EPISODE_REWARD = "episode_reward"
