# empower-rl: one run = algorithm x reward x env x bound (DESIGN.md). Override any of them:
#   python train.py reward=empowerment_icm env=pr2_box bound=vlb
defaults:
  - algorithm: ppo
  - reward: empowerment_icm   # the paper's method as measured best here; its literal reading:
                              # reward=empowerment_icm_paper (docs/results/screen_box.md)
  - bound: jsd            # used by the empowerment rewards only; an env may pick its own
  - env: fetch_box        # (env files override bound, so bound comes first)
  - logger: wandb         # CSV is always written; wandb runs offline
  - collector: default
  - method: null          # an algorithm + reward pair that a figure compares as one curve (fig3e)
  - debug: null           # debug=tiny: every piece once, in seconds, any algorithm (conf/debug/tiny.yaml)
  - _self_
  - experiment: null      # a named run or sweep: experiment=smoke, experiment=<figure>
  - preset: null          # a named variant of the method, over any experiment: preset=paper,
                          # cal_batch, ... (conf/preset/; docs/results/screen_box.md compares them)
  # the debug choice's settings for this algorithm, after the experiment so that they win over
  # a figure's budget (Hydra only resolves a choice in this file's own defaults, and a group
  # must come before the experiment that overrides it: experiment=smoke picks debug=tiny)
  - optional debug/algorithm@_global_: ${debug}_${algorithm}

seed: 0                   # env resets, network init and action sampling
device: cpu               # where the networks train (collector envs always step on CPU)
resume: auto              # auto: continue this run dir's own checkpoint if it has one (a requeued
                          # job, a re-run sweep), else start fresh; a run dir or .pt to continue
                          # from; null: always fresh (refuses a run dir that holds a run)
checkpoint_every_frames: 100000
checkpoint_every_minutes: null   # also checkpoint every N minutes of wall time (a float)
checkpoint_replay: true   # replay algorithms: checkpoints also keep the replay buffer
evaluation:               # the deterministic policy: extrinsic return and success (a skill run: per skill)
  every_frames: 100000    # null: never (the end of training always evaluates when set)
  episodes: 10            # a skill run: per skill (and per-skill metrics, empower_rl/evaluate.py)
  video: false            # true: a GIF of one episode (each skill's) at each evaluation, under
                          # <run dir>/videos and in W&B (offscreen rendering, MUJOCO_GL=egl)
  sampled: true           # also the same episodes with sampled actions (eval/sampled/...: what the
                          # noisy policy does; its own generator, training unchanged): in the confirmation
                          # they scored lifts in six runs whose deterministic evaluations were 0
                          # (docs/results/screen_box.md); false: the deterministic episodes only
progress: true            # the console progress bar
update_threads: null      # torch threads of the trainer during the rewards and the update, while the
                          # collector's workers wait; null: as the collector left it (MultiSyncCollector:
                          # cores minus workers, at least 1: one thread on 2 cores). 2 on 2 cores: SAC 1.41x
                          # end to end with one job, PPO's default job 1.04x, within noise (docs/benchmarks.md);
                          # a sweep whose jobs share the cores was not measured (likely no idle core)

hydra:
  job:
    name: train           # the log file's name (train.log) whichever command started the run:
                          # python train.py, empower-rl or python -m empower_rl
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
