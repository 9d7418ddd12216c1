_target_: empower_rl.bounds.KLDBound
_partial_: true
