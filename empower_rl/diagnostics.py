"""Manipulation diagnostics of a collected batch: what the robot does before it earns reward.

A sparse-reward run reads zero extrinsic return for a long time; these say whether it is
getting anywhere (touching the object, grasping it, moving it, raising it) and feed the
figure tables (``analysis.plot``). All are computed per collected batch ``[num_envs, T]``
from the envs' ``info`` entries (``conf/env/*.yaml: info_keys``) and ``object_state``;
entries an env does not emit are skipped.

    train/contact_fraction       steps with a finger touching the object
    train/grasp_fraction         steps with both fingers touching it
    train/object_moved_fraction  steps in which the object moved more than 1 mm
    train/lifted_fraction        steps with the object more than LIFT_HEIGHT above its rest
    train/object_height_mean     mean object height above rest (m)
    train/object_height_max      per env, the highest it got in the batch; mean over envs (m)
    train/tipped_fraction        steps with the object tilted more than 45 deg (``tilt``)
    train/lift_tipped_fraction   of the lifted steps, those with the object tipped over: the
                                 paper says only empowerment lifts the cylinder upright
"""

from __future__ import annotations

import math

from tensordict import TensorDictBase

#: Lift above rest (m) counted as "lifted": the paper's Fetch reward threshold.
LIFT_HEIGHT = 0.01
#: Tilt (rad) counted as "tipped over".
TIPPED = math.pi / 4
#: Object displacement per step (m) counted as "moved".
MOVED = 1e-3


def manipulation_metrics(batch: TensorDictBase) -> dict[str, float]:
    """The diagnostics above for one batch ``[*E, T]`` of transitions."""
    nxt = batch.get("next")
    keys = nxt.keys()
    out: dict[str, float] = {}
    for key, name in (("contact", "contact_fraction"), ("grasp", "grasp_fraction")):
        if key in keys:
            out[f"train/{name}"] = float(nxt.get(key).float().mean())
    if "object_state" in batch.keys():
        step = nxt.get("object_state")[..., :3] - batch.get("object_state")[..., :3]
        out["train/object_moved_fraction"] = float((step.norm(dim=-1) > MOVED).float().mean())
    if "object_height" not in keys:
        return out
    height = nxt.get("object_height").float()
    lifted = height > LIFT_HEIGHT
    out["train/lifted_fraction"] = float(lifted.float().mean())
    out["train/object_height_mean"] = float(height.mean())
    per_env = height.reshape(-1, height.shape[-1]) if height.ndim > 1 else height.reshape(1, -1)
    out["train/object_height_max"] = float(per_env.max(dim=-1).values.mean())
    if "tilt" in keys:
        tipped = nxt.get("tilt").float() > TIPPED
        out["train/tipped_fraction"] = float(tipped.float().mean())
        if lifted.any():
            out["train/lift_tipped_fraction"] = float(tipped[lifted].float().mean())
    return out
