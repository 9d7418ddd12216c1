# DDPG + HER (Lillicrap et al. 2016; Andrychowicz et al. 2017): the paper's HER baseline on
# env=fetch_pick_place (Figure 3e), with OpenAI baselines' HER defaults. Goal envs only; the
# env's task (its compute_reward) relabels the reward for a substituted goal.
#   python train.py algorithm=ddpg_her env=fetch_pick_place reward=none
_target_: empower_rl.algorithms.ddpg_her.DDPGHER
hidden: [256, 256, 256]       # actor and critic MLPs, ReLU
lr: 1.0e-3                    # actor and critic
gamma: 0.98
polyak: 0.95                  # target <- 0.95 target + 0.05 online ...
target_update_every: 40       # ... once per 40 optimizer steps (one baselines cycle)
batch_size: 256
buffer_size: 1000000          # transitions
replay_k: 4                   # future strategy: relabel 1 - 1/(1+4) = 80 % of each batch
action_l2: 1.0
noise_eps: 0.2                # Gaussian action noise, x max_u, while collecting only
random_eps: 0.3               # probability of a uniformly random action while collecting
clip_obs: 5.0                 # normalized inputs clipped to +-5
clip_return: 50.0             # TD targets clipped to +-1/(1-gamma); null: unclipped
updates_per_frame: 0.4        # baselines: 40 steps per 2 episodes x 50 steps per worker
warmup_frames: 0              # frames stored before the first update (at least batch_size)
reward_update_every: 1        # with an intrinsic reward: train it on every k-th sample
reward_train: sample          # ... (sample), or once on each collected batch (batch); see conf/algorithm/sac.yaml
