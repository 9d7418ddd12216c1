# PPO with the paper's settings (appendix "Experiment Details").
_target_: empower_rl.algorithms.ppo.PPO
hidden: [128, 64, 32]     # policy and value MLPs
lr: 2.0e-4
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
epochs: 10                # passes over each collected batch
minibatch_size: 1000
entropy_coeff: 1.0e-3
critic_coeff: 0.5
max_grad_norm: 1.0
# Not fixed by the paper (docs/results/ says what each choice measured):
scale: state              # TanhNormal scale: state (a second policy head) or param (one log-std per action dim)
scale_init: 1.0           # the untrained policy's scale (scale=param)
policy_head_gain: null    # orthogonal init gain of the policy's last layer (0.01: SB3/CleanRL); null: PyTorch default
obs_norm: false           # running standardization of the policy and critic inputs
# The reward networks train after PPO's epochs, in a thread beside the next batch's collection
# (which does not use them): the same data and steps, other random draws; 1.22-1.25x the old order's
# frames/s on 2 quiet cores (docs/benchmarks.md). false: before the epochs, with the workers waiting
overlap_reward_train: true
