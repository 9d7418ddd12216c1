# @package _global_
# debug=tiny: every piece of a run once, in seconds (2 envs, 2 batches of 50 steps, a checkpoint
# at each batch, an evaluation at the end), with any algorithm, env and experiment: the tests'
# budget, and what experiment=smoke picks.
#   python train.py debug=tiny algorithm=sac reward=icm
#   python train.py -m experiment=fig3a_box debug=tiny seed=0      # a figure's jobs, tiny
# This file only names the choice. Its settings are applied after the experiment, so they win over
# a figure's budget (conf/config.yaml's defaults): conf/debug/algorithm/tiny_<algorithm>.yaml,
# the algorithm's own small knobs, each on top of the algorithm-neutral conf/debug/budget/tiny.yaml.
