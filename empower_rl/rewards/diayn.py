"""DIAYN skill discovery (Eysenbach et al. 2018), the paper's section on skills (Figures 5-6).

A discriminator q(z | s') guesses the episode's skill z from the state it led to; the reward
``log q(z | s') - log p(z)`` (p uniform over K skills) pays a skill for reaching states that
tell it apart from the others, and the discriminator trains on cross-entropy. The skill is a
one-hot ``skill`` entry that the env carries for the whole episode (:func:`skill_primer`, a
TorchRL ``TensorDictPrimer`` drawing one at each reset) and that the policy reads.

Which states the discriminator sees is a config choice (``input_keys``). The default is the
full ``observation`` (robot and object), as DIAYN has it: Figure 6's DIAYN alone moves the arm
in different directions and never touches the object, which is what a discriminator that can
tell skills apart from the arm's pose alone allows; ``input_keys: [object_state]`` would pay
only for moving the object differently.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Annotated, Any

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.data import Composite, OneHot, TensorSpec
from torchrl.envs import TensorDictPrimer
from torchrl.modules import MLP

from empower_rl.constraints import AtLeast, Layers, Positive, PositiveInt, check_arguments
from empower_rl.keys import OBSERVATION, SKILL
from empower_rl.rewards.base import IntrinsicReward, MissingKeyError, require_key

PRIMER = "empower_rl.rewards.diayn.skill_primer"
#: the number of skills when neither the reward nor the primer names one
DEFAULT_SKILLS = 5
#: K, the number of skills: a discriminator needs two to tell apart
Skills = Annotated[int, AtLeast(2, "skills")]


class _FixedSkills:
    """The ``default_value`` of a fixed-skill primer: env i of the batch gets skill
    ``fixed[i % len(fixed)]`` (a class, not a lambda, so that the transform pickles)."""

    def __init__(self, primer: TensorDictPrimer, skills: int, fixed: Sequence[int]) -> None:
        self.primer, self.skills, self.fixed = primer, skills, torch.as_tensor(list(fixed))

    def __call__(self) -> torch.Tensor:
        parent = self.primer.parent  # the env's batch (a clone's spec may not be expanded to it)
        shape = parent.batch_size if parent is not None else self.primer.primers[SKILL].shape[:-1]
        index = self.fixed[torch.arange(shape.numel()) % len(self.fixed)].reshape(shape)
        return nn.functional.one_hot(index, self.skills).bool()


def skill_primer(skills: Skills = DEFAULT_SKILLS, fixed: int | Sequence[int] | None = None) -> TensorDictPrimer:
    """The env transform that draws a skill z ~ Uniform{0..K-1} at each reset of an env and
    keeps it (one-hot ``skill``, bool) through the episode; with ``fixed``, env i always runs
    skill ``fixed[i % len(fixed)]`` instead (one int: every env), for evaluation."""
    check_arguments(skill_primer, skills=skills)
    spec = {SKILL: OneHot(skills, dtype=torch.bool)}
    if fixed is None:
        return TensorDictPrimer(spec, random=True, expand_specs=True)
    given = fixed
    fixed = ([fixed] if isinstance(fixed, int) and not isinstance(fixed, bool)
             else list(fixed) if isinstance(fixed, Sequence) and not isinstance(fixed, str) else [])
    if not fixed or any(not isinstance(k, int) or isinstance(k, bool) or not 0 <= k < skills for k in fixed):
        raise ValueError(f"fixed={given!r}: expected a skill or a non-empty list of skills, integers 0-{skills - 1}")
    primer = TensorDictPrimer(spec, expand_specs=True)
    primer.default_value = {SKILL: _FixedSkills(primer, skills, fixed)}
    return primer


def with_skills(env_cfg: Mapping[str, Any], reward_cfg: Mapping[str, Any] | None) -> tuple[dict, str | None]:
    """``env_cfg`` with what a skill reward needs: the skill primer appended to ``transforms``
    (``skills`` of the component, 5 by default) and ``skill`` added to ``policy_keys``, when a
    component of ``reward_cfg`` reads the skill (``reads_skill``); and a line saying what was
    added (None when nothing was). Both may be given in the config instead; then nothing is."""
    from hydra.utils import get_class

    env_cfg = dict(env_cfg)
    nodes = [c for c in ((reward_cfg or {}).get("components") or {}).values()
             if getattr(get_class(c["_target_"]), "reads_skill", False)]
    if not nodes:
        return env_cfg, None
    skills = {int(DEFAULT_SKILLS if c.get("skills") is None else c["skills"]) for c in nodes}
    if len(skills) > 1:
        raise ValueError(f"reward: the skill components ask for {sorted(skills)} skills; give them one skills value")
    (k,) = skills
    added = []
    transforms = list(env_cfg.get("transforms") or [])
    if not any(isinstance(t, Mapping) and t.get("_target_") == PRIMER for t in transforms):
        transforms.append({"_target_": PRIMER, "skills": k})
        added.append(f"the skill primer ({k} skills) to env.transforms")
    keys = list(env_cfg.get("policy_keys") or [])
    if SKILL not in keys:
        keys.append(SKILL)
        added.append(f"{SKILL!r} to env.policy_keys")
    env_cfg.update(transforms=transforms, policy_keys=keys)
    return env_cfg, ("reward reads the skill: added " + " and ".join(added)) if added else None


class DIAYNReward(IntrinsicReward):
    """DIAYN: reward ``log q(z | s') + log K`` from a discriminator over ``input_keys``.

    Reads ``skill`` [*B, K] (one-hot, the episode's skill) and ``("next", k)`` for each of
    ``input_keys``; writes ``("next", "intrinsic", "diayn")`` [*B].

    Example:
        >>> from torchrl.data import Composite, OneHot, Unbounded
        >>> spec = Composite(observation=Unbounded((6,)), skill=OneHot(3, dtype=torch.bool))
        >>> diayn = DIAYNReward(observation_spec=spec, action_spec=None)
        >>> td = TensorDict({"skill": torch.eye(3, dtype=torch.bool)[[0, 1]],
        ...                  "next": {"observation": torch.zeros(2, 6)}}, [2])
        >>> diayn(td)["next", "intrinsic", "diayn"]  # untrained: q uniform, reward 0
        tensor([0., 0.])
    """

    name = "diayn"
    reads_skill = True

    def __init__(
        self,
        *,
        observation_spec: Composite,
        action_spec: TensorSpec | None = None,
        skills: Skills | None = None,
        input_keys: Sequence[str] = (OBSERVATION,),
        hidden: Layers = (256, 256),
        lr: Positive = 3e-4,
        epochs: PositiveInt = 1,
        minibatch_size: PositiveInt | None = None,
        name: str | None = None,
    ) -> None:
        super().__init__(name=name, lr=lr, epochs=epochs, minibatch_size=minibatch_size)
        if observation_spec is None or SKILL not in observation_spec.keys():
            raise MissingKeyError(f"reward {self.name} reads {SKILL!r}, which the env does not emit; add the skill "
                                  "primer: env.transforms=[{_target_:empower_rl.rewards.diayn.skill_primer,skills:5}]")
        skill = observation_spec[SKILL]
        self.skills = int(skill.shape[-1])
        if self.skills < 2:
            raise ValueError(f"reward {self.name}: the skill has {self.skills} values; DIAYN needs >= 2")
        if skills is not None and skills != self.skills:
            raise ValueError(f"reward {self.name}: skills={skills}, but the env's skill has {self.skills} values")
        self.input_keys = list(input_keys)
        width = sum(int(require_key(observation_spec, k, self.name).shape[-1]) for k in self.input_keys)
        self.discriminator = MLP(in_features=width, out_features=self.skills, num_cells=list(hidden),
                                 activation_class=nn.ReLU)
        nn.init.zeros_(self.discriminator[-1].weight)  # untrained: q uniform, reward 0 everywhere
        nn.init.zeros_(self.discriminator[-1].bias)

    def logits(self, td: TensorDictBase) -> torch.Tensor:
        return self.discriminator(torch.cat([td.get(("next", k)).float() for k in self.input_keys], -1))

    def _skill(self, td: TensorDictBase) -> torch.Tensor:
        return td.get(SKILL).float().argmax(-1)

    def compute(self, td: TensorDictBase) -> torch.Tensor:
        log_q = torch.log_softmax(self.logits(td), -1)
        return log_q.gather(-1, self._skill(td).unsqueeze(-1)).squeeze(-1) + math.log(self.skills)

    def loss(self, td: TensorDictBase) -> TensorDict:
        logits = self.logits(td)
        loss = nn.functional.cross_entropy(logits.reshape(-1, self.skills), self._skill(td).reshape(-1))
        return TensorDict({f"loss_{self.name}": loss}, [])
