# JSD: f-GAN critic T(a, s, s^ex'), loss sp(-T(a)) + sp(T(a~)) - log 4, reward T (paper eq. ConditionalJSD).
# The empowerment reward calls this partial with x_dim/y_dim/z_dim from the specs.
# Network: the paper's Fetch T network, six FC layers (512, 512, 216, 128, 64, 32).
_target_: empower_rl.bounds.JSDBound
_partial_: true
hidden: [512, 512, 216, 128, 64, 32]
glu_layers: 0
glu_gates: 256
activation: relu
zero_init: true           # the untrained critic outputs "no information"; false: PyTorch default init (docs/results/diagnosis.md)
centered: false           # with zero_init: PyTorch init minus a frozen copy of it, T still starts at "no information" (docs/mi_benchmark.md, held-out)
