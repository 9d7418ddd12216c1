"""empower-rl: empowerment-based intrinsic motivation on TorchRL and Hydra."""

from empower_rl.notices import drop_unactionable_notices

drop_unactionable_notices()  # before anything imports gymnasium-robotics (empower_rl/notices.py)
