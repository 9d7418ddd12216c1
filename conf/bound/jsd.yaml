_target_: empower_rl.bounds.JSDBound
_partial_: true
