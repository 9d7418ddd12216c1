# @package _global_
# Issue 26's screening of Empowerment+ICM variants on Fetch box lifting: each preset of
# conf/preset/ (ICM alone and the batch switch as references) x 3 seeds x 500k frames, all
# arms reaching 250k before any goes on (analysis.staged). Declared readouts per arm at 250k
# and 500k (last 10 % of frames; analysis.plot --table): finger contact, grasp, object height,
# lift reward, evaluation success, entropy, train/empowerment_share (steps with w_icm < 0.5)
# and train/auc_moved/empowerment (does the empowerment reward pay for moving the box).
# Results and verdicts: docs/results/screen_box.md.
#   python -m empower_rl.analysis.staged screen_box --root $HOME/runs/screen_box --stages 250000,500000 \
#       --parallel 2 -- logger=csv progress=false checkpoint_every_frames=50000
#   python -m empower_rl.analysis.plot $HOME/runs/screen_box --metric train/grasp_fraction --out screen.png --table screen.md
defaults:
  - override /env: fetch_box
collector:
  total_frames: 500000
logger:
  group: screen_box   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/screen_box/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      preset: icm,batch,paper,cal,cal_batch,cal_stagger,cal_batch_ema,cal_batch_center,cal_batch_critic,cal_batch_change,cal_batch_entropy
      seed: range(3)
