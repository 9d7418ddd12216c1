"""empower-rl: empowerment-based intrinsic motivation on TorchRL and Hydra."""
