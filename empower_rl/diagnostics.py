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
    train/auc_moved/<name>       for each intrinsic reward, P(its raw value on a moved step >
                                 on a still one): does it pay for moving the object (0.5: no)?
    train/empowerment_share      steps with the adaptive weight w_icm < 0.5 (empowerment leads)
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from empower_rl.keys import INTRINSIC, NORM, OBJECT_STATE, W_ICM

#: Lift above rest (m) counted as "lifted": the paper's Fetch reward threshold.
LIFT_HEIGHT = 0.01
#: Tilt (rad) counted as "tipped over".
TIPPED = math.pi / 4
#: Object displacement per step (m) counted as "moved".
MOVED = 1e-3


def auc(pos: torch.Tensor, neg: torch.Tensor) -> float:
    """P(a random ``pos`` value > a random ``neg`` one), ties counted half (Mann-Whitney U)."""
    if pos.numel() == 0 or neg.numel() == 0:
        return float("nan")
    both = torch.cat([pos, neg]).double()
    ranks = torch.empty_like(both)
    order = both.argsort()
    ranks[order] = torch.arange(1, both.numel() + 1, dtype=torch.float64)
    # average ranks over ties
    values, inverse, counts = torch.unique(both, return_inverse=True, return_counts=True)
    sums = torch.zeros_like(values).index_add_(0, inverse, ranks)
    ranks = (sums / counts)[inverse]
    u = ranks[: pos.numel()].sum() - pos.numel() * (pos.numel() + 1) / 2
    return float(u / (pos.numel() * neg.numel()))


def manipulation_metrics(batch: TensorDictBase) -> dict[str, float]:
    """The diagnostics above for one batch ``[*E, T]`` of transitions."""
    nxt = batch.get("next")
    keys = nxt.keys()
    out: dict[str, float] = {}
    for key, name in (("contact", "contact_fraction"), ("grasp", "grasp_fraction")):
        if key in keys:
            out[f"train/{name}"] = float(nxt.get(key).float().mean())
    if OBJECT_STATE in batch.keys():
        step = nxt.get(OBJECT_STATE)[..., :3] - batch.get(OBJECT_STATE)[..., :3]
        moved = step.norm(dim=-1) > MOVED
        out["train/object_moved_fraction"] = float(moved.float().mean())
        if INTRINSIC in keys:
            out.update(intrinsic_metrics(nxt.get(INTRINSIC), moved))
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


def intrinsic_metrics(intrinsic: TensorDictBase, moved: torch.Tensor) -> dict[str, float]:
    """``train/auc_moved/<name>`` of each raw intrinsic reward in ``intrinsic`` (the
    ``("next", "intrinsic")`` entries, ``[*B]``) and ``train/empowerment_share``."""
    out = {}
    for name, value in intrinsic.items():
        if name == W_ICM:
            out["train/empowerment_share"] = float((value < 0.5).float().mean())
        elif not name.endswith(NORM) and moved.any() and not moved.all():
            out[f"train/auc_moved/{name}"] = auc(value[moved].float(), value[~moved].float())
    return out
