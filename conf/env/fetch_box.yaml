# Fetch lifting a 0.05 m cube (Figure 2a); reward 50 (h - 0.01) while the gripper centre is within 0.01 m of its centre.
defaults:
  - base/fetch_lift@_here_
  - _self_

name: fetch_box
task: EmpowerRL/FetchBox-v0
