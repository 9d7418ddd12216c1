"""Lower bounds on the conditional mutual information I(X; Y | Z): VLB, KLD and JSD.

The paper ("Mutual Information", appendix "Derivation of Mutual Information Lower Bounds")
estimates empowerment I(a_t; s^ex_{t+1} | s_t) with one of three bounds. Each bound here is an
``nn.Module`` over the same three roles,

===========  ====================  ==========================================
role         RL (empowerment)      synthetic benchmark (paper appendix B)
===========  ====================  ==========================================
``x`` [B,dx] action a_t            X = Z + e
``y`` [B,dy] next object state     Y = Z + X Z + f  (or f where Z <= 0)
``z`` [B,dz] state s_t             Z
===========  ====================  ==========================================

and has two methods: ``loss(x, y, z, *, log_px, x_neg)``, a scalar to minimize, and
``pointwise(x, y, z, *, log_px)`` ``-> [B]``, the per-sample MI estimate the empowerment reward
uses. Whatever the bound needs to know about p(x|z) (the policy in RL, the known Gaussian in the
benchmark) the caller passes in, so no bound knows the policy:

- :class:`VLBBound` (paper eq. VariationalLowerBound, conditional form): a Gaussian
  q(x|y,z) trained by maximum likelihood; pointwise ``log q(x|y,z) - log p(x|z)`` with
  ``log_px = log p(x|z)`` supplied by the caller (log pi(a|s) in RL). Its average over
  p(x,y|z) is I(X;Y|Z=z) - E_y KL(p(x|y,z) || q(x|y,z)) <= I(X;Y|Z=z) for every z.
- :class:`KLDBound` (eq. ConditionalKLD, the NWJ form E_p[T] - E_q[e^{T-1}]): the optimal
  critic is T* = 1 + log p(x,y|z) / (p(x|z) p(y|z)), so the Shannon pointwise MI is T - 1.
- :class:`JSDBound` (eq. ConditionalJSD, the f-GAN form with softplus, trained with the
  paper's loss sp(-T(x,y,z)) + sp(T(x~,y,z)) - log 4): the optimal critic of this
  parameterization is T* = log p(x,y|z) / (p(x|z) p(y|z)), so T itself (the paper's reward)
  is the Shannon pointwise MI; the JS-divergence value is the negated loss.

Negatives x~ ~ p(x|z) for KLD/JSD are paired with the positive's (y, z): that is how the
product p(x|z) p(y|z) is sampled given z (the policy resamples an action at s_t in RL).

Every bound standardizes its network input with running moments (:class:`empower_rl.moments.RunningMoments`):
call ``update_normalizer(x, y, z)`` on each training batch before ``loss`` (RL) or once on
the whole data set (benchmark); the moments live in ``state_dict``.

A conditional MI per z, I(X; Y | Z = z), is the average of ``pointwise`` over several
(x, y) ~ p(x, y | z); :meth:`MIBound.conditional_mi` does that average for ``[K, B, d]``
inputs (K draws for each of B values of z).

Example:
    >>> import torch
    >>> bound = JSDBound(2, 2, 2, hidden=(16,))
    >>> z = torch.randn(8, 2); x = z + torch.randn(8, 2); y = x * z
    >>> loss = bound.loss(x, y, z, x_neg=z + torch.randn(8, 2))
    >>> loss.shape, bound.pointwise(x, y, z).shape
    (torch.Size([]), torch.Size([8]))
"""

from __future__ import annotations

import copy
import math

import torch
import torch.nn.functional as F
from torch import nn

from empower_rl.constraints import Interval, Layers, NonNegativeInt, PositiveInt
from empower_rl.moments import RunningMoments
from empower_rl.nets import Activation, glu_mlp, zero_output_layer

__all__ = ["MIBound", "VLBBound", "KLDBound", "JSDBound", "BOUNDS", "make_bound"]

# The paper's networks (appendix "Empowerment Implementation").
PAPER_T_HIDDEN: tuple[int, ...] = (512, 512, 216, 128, 64, 32)
PAPER_VLB_HIDDEN: tuple[int, ...] = (128, 64)
PAPER_VLB_GLU_LAYERS = 4
PAPER_VLB_GLU_GATES = 256


class MIBound(nn.Module):
    """What every bound provides: a training loss and a pointwise MI estimate.

    Subclasses implement :meth:`loss` and :meth:`pointwise`; shapes are ``x [B, x_dim]``,
    ``y [B, y_dim]``, ``z [B, z_dim]``.
    """

    #: whether :meth:`pointwise` needs ``log_px`` (VLB) or :meth:`loss` needs ``x_neg`` (T bounds)
    needs_log_px: bool = False
    needs_x_neg: bool = False

    def __init__(self, x_dim: int, y_dim: int, z_dim: int) -> None:
        super().__init__()
        self.x_dim, self.y_dim, self.z_dim = int(x_dim), int(y_dim), int(z_dim)

    @torch.no_grad()
    def update_normalizer(self, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor) -> None:
        """Pool a batch ``[B, d]`` into the running input moments the networks standardize with.

        Call it on each training batch (RL) or once on the whole data set (benchmark); until
        it is called the networks see raw inputs.
        """
        self._check(x, y, z)
        self.norm.update(self._net_input(x, y, z))

    def _net_input(self, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        raise NotImplementedError

    def loss(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        z: torch.Tensor,
        *,
        log_px: torch.Tensor | None = None,
        x_neg: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """A scalar to minimize on a batch of samples (x, y, z) ~ p(x, y, z)."""
        raise NotImplementedError

    def pointwise(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        z: torch.Tensor,
        *,
        log_px: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """The per-sample Shannon MI estimate ``[B]`` (the empowerment reward)."""
        raise NotImplementedError

    @torch.no_grad()
    def conditional_mi(
        self,
        x: torch.Tensor,
        y: torch.Tensor,
        z: torch.Tensor,
        *,
        log_px: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """I(X; Y | Z = z) for each z: :meth:`pointwise` averaged over K draws (x, y) | z.

        Args:
            x: ``[K, B, x_dim]``, K draws from p(x | z_b) for each of the B values z_b.
            y: ``[K, B, y_dim]``, drawn with x from p(y | x, z_b).
            z: ``[B, z_dim]``.
            log_px: ``[K, B]`` log p(x | z), for bounds that need it (VLB).

        Returns:
            ``[B]``; its Monte Carlo error falls as 1/sqrt(K).
        """
        k, b = x.shape[:2]
        zz = z.unsqueeze(0).expand(k, b, z.shape[-1]).reshape(k * b, -1)
        lp = None if log_px is None else log_px.reshape(k * b)
        pw = self.pointwise(x.reshape(k * b, -1), y.reshape(k * b, -1), zz, log_px=lp)
        return pw.reshape(k, b).mean(0)

    def _check(self, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor) -> None:
        for name, t, d in (("x", x, self.x_dim), ("y", y, self.y_dim), ("z", z, self.z_dim)):
            if t.shape[-1] != d:
                raise ValueError(f"{name}: last dim {t.shape[-1]}, this bound was built for {d}")


class VLBBound(MIBound):
    """Variational lower bound with a Gaussian q(x | y, z) (paper eq. VariationalLowerBound).

    I(X;Y|Z) >= E[log q(x|y,z) - log p(x|z)]; q is a diagonal Gaussian whose mean and log-std
    come from one network of (y, z). With the defaults that network is the paper's PR2
    empowerment network: four GLU layers of 256 gates, then fully connected (128, 64).

    ``loss`` is the negative log-likelihood ``-mean log q(x|y,z)`` (it does not need p(x|z));
    ``pointwise`` is ``log q(x|y,z) - log_px``, where the caller supplies ``log_px = log p(x|z)``:
    the policy's log-probability of the action in RL, the known Gaussian N(x; z, 1) in the
    benchmark.

    Args:
        x_dim, y_dim, z_dim: widths of x (action), y (next object state), z (state).
        hidden: fully connected widths after the GLU stack.
        glu_layers: GLU layers before them (0: a plain MLP).
        glu_gates: gates per GLU layer.
        activation: nonlinearity of the fully connected layers.
        log_std_bounds: (min, max) of q's log-std; a tanh squashes into it, which keeps the
            likelihood finite early in training without clipping gradients.

    Example:
        >>> import torch
        >>> bound = VLBBound(1, 1, 1, hidden=(16,), glu_layers=0)
        >>> z = torch.randn(4, 1); x = z + torch.randn(4, 1); y = x * z
        >>> log_px = torch.distributions.Normal(z, 1.0).log_prob(x).sum(-1)
        >>> bound.loss(x, y, z).shape, bound.pointwise(x, y, z, log_px=log_px).shape
        (torch.Size([]), torch.Size([4]))
    """

    needs_log_px = True

    def __init__(
        self,
        x_dim: int,
        y_dim: int,
        z_dim: int,
        *,
        hidden: Layers = PAPER_VLB_HIDDEN,
        glu_layers: NonNegativeInt = PAPER_VLB_GLU_LAYERS,
        glu_gates: PositiveInt = PAPER_VLB_GLU_GATES,
        activation: Activation = "relu",
        log_std_bounds: Interval = (-5.0, 2.0),
    ) -> None:
        super().__init__(x_dim, y_dim, z_dim)
        self.net = glu_mlp(
            y_dim + z_dim,
            2 * x_dim,
            glu_layers=glu_layers,
            glu_gates=glu_gates,
            hidden=tuple(hidden),
            activation=activation,
        )
        self.norm = RunningMoments((y_dim + z_dim,), eps=1e-6)
        self.log_std_bounds = (float(log_std_bounds[0]), float(log_std_bounds[1]))

    def _net_input(self, x, y, z):
        return torch.cat([y, z], dim=-1)

    def q_params(self, y: torch.Tensor, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-std of q(x | y, z), each ``[B, x_dim]``."""
        out = self.net(self.norm(torch.cat([y, z], dim=-1)))
        mean, raw = out.split(self.x_dim, dim=-1)
        lo, hi = self.log_std_bounds
        log_std = lo + 0.5 * (hi - lo) * (torch.tanh(raw) + 1.0)
        return mean, log_std

    def log_q(self, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """log q(x | y, z), ``[B]``."""
        self._check(x, y, z)
        mean, log_std = self.q_params(y, z)
        zsc = (x - mean) * torch.exp(-log_std)
        return (-0.5 * zsc.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)

    def loss(self, x, y, z, *, log_px=None, x_neg=None):  # noqa: D102 (documented on the class)
        return -self.log_q(x, y, z).mean()

    def pointwise(self, x, y, z, *, log_px=None):  # noqa: D102
        if log_px is None:
            raise ValueError(
                "VLBBound.pointwise needs log_px = log p(x|z) (the policy's log-prob of x)"
            )
        return self.log_q(x, y, z) - log_px


class _CriticBound(MIBound):
    """A bound from a critic T(x, y, z) -> [B]; subclasses set the loss and read MI from T.

    The critic's start: ``zero_init`` zeroes its output layer (T starts at ``no_information``
    everywhere, so an untrained critic pays nothing), ``init_gain`` > 0 scales that layer's
    initial weights instead of zeroing them, and ``centered`` (with ``zero_init``) keeps
    PyTorch's init and subtracts a frozen copy of the initial network: T starts at exactly
    ``no_information`` and trains as fast as from PyTorch's init, for ~40 % more critic forward
    time. Measured on a held-out MI setting (docs/mi_benchmark.md, "Held-out settings"): a
    zeroed output layer's JSD RMSE is ~1.8x PyTorch init's within the same budget, the centred
    start's equals it.
    """

    needs_x_neg = True
    #: the critic value that means "no information" (pointwise MI 0): what zero_init starts at
    no_information: float = 0.0

    def __init__(
        self,
        x_dim: int,
        y_dim: int,
        z_dim: int,
        *,
        hidden: Layers = PAPER_T_HIDDEN,
        glu_layers: NonNegativeInt = 0,
        glu_gates: PositiveInt = 256,
        activation: Activation = "relu",
        zero_init: bool = True,
        init_gain: float = 0.0,
        centered: bool = False,
    ) -> None:
        super().__init__(x_dim, y_dim, z_dim)
        self.net = glu_mlp(
            x_dim + y_dim + z_dim,
            1,
            glu_layers=glu_layers,
            glu_gates=glu_gates,
            hidden=tuple(hidden),
            activation=activation,
        )
        #: with ``centered``, a frozen copy of the initial network, subtracted from its output
        self.initial: nn.Module | None = None
        if zero_init and centered:  # "no information" everywhere, PyTorch's init to learn from
            self.initial = copy.deepcopy(self.net).requires_grad_(False)
        elif zero_init:  # the untrained critic says "no information" everywhere (init_gain: nearly)
            zero_output_layer(self.net, bias=self.no_information, gain=init_gain)
        self.norm = RunningMoments((x_dim + y_dim + z_dim,), eps=1e-6)

    def _net_input(self, x, y, z):
        return torch.cat([x, y, z], dim=-1)

    def critic(self, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
        """T(x, y, z), ``[...]`` for inputs ``[..., d]`` (leading dims broadcast)."""
        self._check(x, y, z)
        lead = torch.broadcast_shapes(x.shape[:-1], y.shape[:-1], z.shape[:-1])
        h = torch.cat(
            [
                x.expand(*lead, self.x_dim),
                y.expand(*lead, self.y_dim),
                z.expand(*lead, self.z_dim),
            ],
            dim=-1,
        )
        h = self.norm(h)
        t = self.net(h)
        if self.initial is not None:
            t = t - self.initial(h) + self.no_information
        return t.squeeze(-1)

    def _scores(
        self, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor, x_neg: torch.Tensor | None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        if x_neg is None:
            raise ValueError(
                f"{type(self).__name__}.loss needs x_neg: x~ ~ p(x|z) paired with each (y, z) "
                "(actions resampled from the policy in RL), shape [B, x_dim] or [M, B, x_dim]"
            )
        # [M, B, x_dim] negatives reuse each (y, z) M times: more product samples per positive.
        return self.critic(x, y, z), self.critic(x_neg, y, z)


class KLDBound(_CriticBound):
    """KL (NWJ / MINE-f) bound, paper eq. ConditionalKLD: E_p[T] - E_{p(x|z)p(y|z)}[e^{T-1}].

    The critic T(x, y, z) is an MLP of (x, y, z), with the paper's T network (512, 512, 216, 128,
    64, 32) by default. At the optimum T* = 1 + log p(x,y|z)/(p(x|z)p(y|z)), so
    ``pointwise`` returns T - 1, whose average over p(x, y | z) is the Shannon I(X; Y | Z = z).

    ``loss(x, y, z, x_neg=...)`` is the negated bound; ``x_neg`` ``[B, x_dim]`` or
    ``[M, B, x_dim]`` holds draws x~ ~ p(x|z) paired with the same (y, z).

    Example:
        >>> import torch
        >>> bound = KLDBound(1, 1, 1, hidden=(16,))
        >>> z = torch.randn(4, 1); x = z + torch.randn(4, 1); y = x * z
        >>> bound.loss(x, y, z, x_neg=z + torch.randn(3, 4, 1)).shape
        torch.Size([])
    """

    no_information = 1.0  # T* = 1 + log-ratio

    def loss(self, x, y, z, *, log_px=None, x_neg=None):  # noqa: D102
        t_pos, t_neg = self._scores(x, y, z, x_neg)
        return -(t_pos.mean() - torch.exp(t_neg - 1.0).mean())

    def pointwise(self, x, y, z, *, log_px=None):  # noqa: D102
        return self.critic(x, y, z) - 1.0


class JSDBound(_CriticBound):
    """Jensen-Shannon bound, paper eq. ConditionalJSD, trained with the paper's loss.

    ``loss = mean sp(-T(x, y, z)) + mean sp(T(x~, y, z)) - log 4``, the negated JSD bound, where
    sp is softplus and x~ ~ p(x|z) (sampled from the policy in RL). sigmoid(T) is then a
    classifier of joint vs product samples, whose optimum is T* = log p(x,y|z)/(p(x|z)p(y|z)):
    ``pointwise`` returns T (the paper's empowerment reward), and its average over
    p(x, y | z) estimates the Shannon I(X; Y | Z = z), not only the JS divergence.

    The critic is the paper's Fetch T network (512, 512, 216, 128, 64, 32) by default.

    Example:
        >>> import torch
        >>> bound = JSDBound(1, 1, 1, hidden=(16,))
        >>> z = torch.randn(4, 1); x = z + torch.randn(4, 1); y = x * z
        >>> bound.loss(x, y, z, x_neg=z + torch.randn(4, 1)).shape
        torch.Size([])
    """

    def loss(self, x, y, z, *, log_px=None, x_neg=None):  # noqa: D102
        t_pos, t_neg = self._scores(x, y, z, x_neg)
        return F.softplus(-t_pos).mean() + F.softplus(t_neg).mean() - math.log(4.0)

    def pointwise(self, x, y, z, *, log_px=None):  # noqa: D102
        return self.critic(x, y, z)


BOUNDS: dict[str, type[MIBound]] = {"vlb": VLBBound, "kld": KLDBound, "jsd": JSDBound}


def make_bound(name: str, x_dim: int, y_dim: int, z_dim: int, **kwargs) -> MIBound:
    """Build a bound by its short name (``vlb``, ``kld``, ``jsd``); kwargs go to its class."""
    try:
        cls = BOUNDS[name]
    except KeyError:
        raise ValueError(f"bound={name!r}: no such bound; choose one of {', '.join(BOUNDS)}") from None
    return cls(x_dim, y_dim, z_dim, **kwargs)
