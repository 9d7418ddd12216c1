# The extrinsic task reward alone (RewardMix still writes extrinsic_reward and reward).
_target_: empower_rl.rewards.make_reward
components: {}
beta: 0.01                # r = r^e + beta * r^i (the paper's 0.01)
normalize: true           # divide each intrinsic reward by its running std (RewardMix, rewards/mix.py)
norm_center: false        # also subtract its running mean (not the paper's)
norm_window: null         # the running moments pool at most this many values (an EMA); null: all history
adaptive: null            # the paper's adaptive ICM/empowerment weights (reward=empowerment_icm)
