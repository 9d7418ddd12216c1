# @package _global_
# preset=cal_batch with the critic reading the object's change s^ex_{t+1} - s^ex_t (the same MI
# given s_t) instead of s^ex_{t+1}.
defaults:
  - cal_batch
reward:
  components:
    empowerment:
      object_change: true
