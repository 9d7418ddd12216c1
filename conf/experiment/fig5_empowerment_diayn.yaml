# @package _global_
# Figure 5, Fetch lifting a box with five skills: DIAYN combined with the paper's
# Empowerment+ICM learns skills that interact with the box (push it in different directions,
# lift it). The paper shows one qualitative run and gives no budget; 3 seeds, 2M frames is ours.
#   python train.py -m experiment=fig5_empowerment_diayn hydra.sweep.dir=$HOME/runs/fig5
#   python -m empower_rl.analysis.staged fig5_empowerment_diayn --root $HOME/runs/skills \
#       --stages 500000,1000000,2000000 --seeds 0 -- logger=csv progress=false   # CPU-sized
#   python -m empower_rl.analysis.skills $HOME/runs/skills/empowerment_diayn-s0 --out fig5   # per-skill table
#   python -m empower_rl.analysis.video $HOME/runs/skills/empowerment_diayn-s0 --all-skills --out fig5
# The mix of DIAYN with Empowerment+ICM is a config choice (conf/reward/empowerment_diayn.yaml).
defaults:
  - override /env: fetch_box
  - override /reward: empowerment_diayn
collector:
  total_frames: 2000000
logger:
  group: fig5_empowerment_diayn
hydra:
  sweep:
    dir: multirun/fig5_empowerment_diayn/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward: empowerment_diayn
      seed: range(3)
