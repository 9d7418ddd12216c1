# VLB: log q(a | s^ex', s) - log pi(a | s) with a Gaussian q (paper eq. VariationalLowerBound).
# The empowerment reward calls this partial with x_dim/y_dim/z_dim from the specs.
# Network: the paper's PR2 empowerment network, four GLU layers of 256 gates then FC (128, 64).
_target_: empower_rl.bounds.VLBBound
_partial_: true
glu_layers: 4
glu_gates: 256
hidden: [128, 64]
activation: relu
log_std_bounds: [-5.0, 2.0]
