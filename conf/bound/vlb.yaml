_target_: empower_rl.bounds.VLBBound
_partial_: true
