# The extrinsic task reward alone (RewardMix still writes extrinsic_reward and reward).
_target_: empower_rl.rewards.make_reward
components: {}
beta: 0.01
normalize: true
