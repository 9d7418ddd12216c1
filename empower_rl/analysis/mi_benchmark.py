"""The paper's MI-bound benchmark (appendix "Comparison of Mutual Information Lower Bounds").

Distribution (d independent coordinates, each as in the paper):

    Z ~ N(0, sigma_z^2),  X = Z + e,  e ~ N(0, 1),
    Y = Z + X Z + f  if Z > 0  else  f,  f ~ N(0, n^2),

so I(X; Y | Z = z) = sum_i 1[z_i > 0] * 0.5 log(1 + z_i^2 / n^2) (a bivariate Gaussian per
coordinate). Each bound of :mod:`empower_rl.bounds` (the modules the empowerment reward trains)
is trained on ``size`` samples of (x, y, z), then evaluated on held-out z: for each held-out
z its conditional MI estimate is the bound's ``pointwise`` averaged over ``eval_k`` draws
(x, y) ~ p(x, y | z) (:meth:`MIBound.conditional_mi`), and the RMSE against the truth over
the held-out z is the number compared with the paper's Table I.

What each bound needs from p(x | z) comes from the known conditional N(z, 1): VLB gets
``log_px = log N(x; z, 1)`` (the role of log pi(a|s)); KLD/JSD get negatives x~ ~ N(z, 1)
paired with each positive's (y, z), drawn fresh at every step (as a policy resamples actions).

    python -m empower_rl.analysis.mi_benchmark --json docs/mi_benchmark.json
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import torch

from empower_rl.bounds import BOUNDS, MIBound, make_bound

# Table I of the paper: RMSE per (dim, size) for VLB, KLD, JSD, and its theoretical average MI.
PAPER_TABLE_I: dict[tuple[int, int], dict[str, float]] = {
    (1, 20000): {"vlb": 0.0713, "kld": 0.1661, "jsd": 0.1594},
    (1, 40000): {"vlb": 0.0424, "kld": 0.1291, "jsd": 0.1242},
    (1, 60000): {"vlb": 0.0502, "kld": 0.1509, "jsd": 0.1785},
    (2, 20000): {"vlb": 0.0974, "kld": 0.3745, "jsd": 0.2578},
    (2, 40000): {"vlb": 0.1121, "kld": 0.3517, "jsd": 0.3292},
    (2, 60000): {"vlb": 0.0942, "kld": 0.2139, "jsd": 0.2105},
    (3, 20000): {"vlb": 0.1594, "kld": 0.4825, "jsd": 0.4573},
    (3, 40000): {"vlb": 0.1508, "kld": 0.4828, "jsd": 0.4573},
    (3, 60000): {"vlb": 0.1407, "kld": 0.4129, "jsd": 0.3176},
    (4, 20000): {"vlb": 0.2222, "kld": 0.5879, "jsd": 0.5406},
    (4, 40000): {"vlb": 0.1665, "kld": 0.6092, "jsd": 0.4101},
    (4, 60000): {"vlb": 0.1611, "kld": 0.4928, "jsd": 0.4326},
}
PAPER_TRUE_MI: dict[int, float] = {1: 0.2911, 2: 0.5821, 3: 0.8732, 4: 1.1643}


# ----------------------------------------------------------------------------- distribution


def sample_y(x: torch.Tensor, z: torch.Tensor, noise: float, gen: torch.Generator) -> torch.Tensor:
    """Y given X and Z, elementwise: Z + X Z + f where Z > 0, else f; f ~ N(0, noise^2)."""
    f = noise * torch.randn(x.shape, generator=gen)
    return torch.where(z > 0, z + x * z, torch.zeros_like(z)) + f


def sample_joint(
    n: int, dim: int, *, sigma_z: float, noise: float, gen: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """n samples (x, y, z) of the appendix distribution, each ``[n, dim]``."""
    z = sigma_z * torch.randn(n, dim, generator=gen)
    x = z + torch.randn(n, dim, generator=gen)
    return x, sample_y(x, z, noise, gen), z


def sample_x(z: torch.Tensor, gen: torch.Generator, k: int | None = None) -> torch.Tensor:
    """x ~ p(x | z) = N(z, 1): ``[B, d]``, or ``[k, B, d]`` when k is given."""
    shape = z.shape if k is None else (k, *z.shape)
    return z + torch.randn(shape, generator=gen)


def log_px(x: torch.Tensor, z: torch.Tensor) -> torch.Tensor:
    """log p(x | z) = sum_i log N(x_i; z_i, 1), ``[...]`` for ``[..., d]`` inputs."""
    return (-0.5 * (x - z).pow(2) - 0.5 * math.log(2 * math.pi)).sum(-1)


def true_cmi(z: torch.Tensor, noise: float) -> torch.Tensor:
    """I(X; Y | Z = z) = sum_i 1[z_i > 0] 0.5 log(1 + z_i^2 / n^2), ``[B]``."""
    per = 0.5 * torch.log1p(z.pow(2) / noise**2) * (z > 0)
    return per.sum(-1)


def true_average_mi(dim: int, *, sigma_z: float, noise: float) -> float:
    """E_z I(X; Y | Z = z) by quadrature over the half line z > 0 (``dim`` equal terms)."""
    z = torch.linspace(0.0, 12.0 * sigma_z, 200_001, dtype=torch.float64)
    dens = torch.exp(-0.5 * (z / sigma_z) ** 2) / (sigma_z * math.sqrt(2 * math.pi))
    return dim * float(torch.trapezoid(0.5 * torch.log1p(z**2 / noise**2) * dens, z))


# ----------------------------------------------------------------------------- training


@dataclass
class BenchConfig:
    """Training and evaluation settings; the defaults are what produced docs/mi_benchmark.md."""

    steps: int = 6000
    eval_every: int = 250
    batch_size: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-4
    val_frac: float = 0.1
    negatives: int = 2
    eval_z: int = 256
    eval_k: int = 4096
    hidden: dict[str, tuple[int, ...]] = field(
        default_factory=lambda: {"vlb": (128,), "kld": (128,), "jsd": (128,)}
    )
    glu_layers: int = 2
    glu_gates: int = 256
    activation: str = "relu"
    zero_init: bool = True  # the critics' output layer starts at "no information" (the RL default)
    init_gain: float = 0.0  # with zero_init: its initial weights x this instead of zeros
    centered: bool = False  # with zero_init: PyTorch init minus a frozen copy of it (bounds._CriticBound)

    def bound_kwargs(self, name: str) -> dict:
        """Constructor kwargs for bound ``name`` (the network used in the table)."""
        kwargs = {
            "hidden": tuple(self.hidden[name]),
            "activation": self.activation,
            "glu_layers": self.glu_layers,
            "glu_gates": self.glu_gates,
        }
        if BOUNDS[name].needs_x_neg:  # the critic bounds
            kwargs.update(zero_init=self.zero_init, init_gain=self.init_gain, centered=self.centered)
        return kwargs


def _loss(
    bound: MIBound, x: torch.Tensor, y: torch.Tensor, z: torch.Tensor, m: int, gen: torch.Generator
) -> torch.Tensor:
    x_neg = sample_x(z, gen, m) if bound.needs_x_neg else None
    return bound.loss(x, y, z, log_px=log_px(x, z), x_neg=x_neg)


def train_bound(
    bound: MIBound,
    data: tuple[torch.Tensor, torch.Tensor, torch.Tensor],
    cfg: BenchConfig,
    gen: torch.Generator,
) -> dict:
    """Train ``bound`` on ``data``: Adam, cosine-decayed lr, early stopping on a held-out split.

    Training runs ``cfg.steps`` minibatch steps whatever the data size (a larger set is seen
    fewer times rather than trained longer, which keeps the grid's cost flat across sizes).
    Every ``cfg.eval_every`` steps the loss on the split (negatives drawn once, so checks
    compare on equal terms) decides which weights the returned bound keeps.
    """
    x, y, z = data
    n = x.shape[0]
    n_val = max(1, int(cfg.val_frac * n))
    perm = torch.randperm(n, generator=gen)
    val, tr = perm[:n_val], perm[n_val:]
    xv, yv, zv = x[val], y[val], z[val]
    val_gen = torch.Generator().manual_seed(int(torch.randint(2**31, (1,), generator=gen)))
    xv_neg = sample_x(zv, val_gen, cfg.negatives) if bound.needs_x_neg else None

    bound.update_normalizer(x[tr], y[tr], z[tr])
    opt = torch.optim.Adam(bound.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.steps)
    best, best_state, best_step = math.inf, copy.deepcopy(bound.state_dict()), 0
    order, pos = tr[torch.randperm(len(tr), generator=gen)], 0
    for step in range(1, cfg.steps + 1):
        if pos + cfg.batch_size > len(order):
            order, pos = tr[torch.randperm(len(tr), generator=gen)], 0
        idx = order[pos : pos + cfg.batch_size]
        pos += cfg.batch_size
        bound.train()
        loss = _loss(bound, x[idx], y[idx], z[idx], cfg.negatives, gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        sched.step()
        if step % cfg.eval_every == 0 or step == cfg.steps:
            bound.eval()
            with torch.no_grad():
                v = float(bound.loss(xv, yv, zv, log_px=log_px(xv, zv), x_neg=xv_neg))
            if v < best:
                best, best_state, best_step = v, copy.deepcopy(bound.state_dict()), step
    bound.load_state_dict(best_state)
    bound.eval()
    return {"best_val_loss": best, "best_step": best_step, "epochs_seen": cfg.steps * cfg.batch_size / len(tr)}


@torch.no_grad()
def estimate_cmi(
    bound: MIBound,
    z: torch.Tensor,
    *,
    k: int,
    noise: float,
    gen: torch.Generator,
    chunk_rows: int = 1 << 19,
) -> torch.Tensor:
    """The bound's I(X; Y | Z = z) for each row of ``z`` ``[B, d]``: pointwise averaged over k draws."""
    out = []
    per = max(1, chunk_rows // k)
    for zc in z.split(per):
        xs = sample_x(zc, gen, k)
        ys = sample_y(xs, zc.expand_as(xs), noise, gen)
        out.append(bound.conditional_mi(xs, ys, zc, log_px=log_px(xs, zc)))
    return torch.cat(out)


def run_cell(
    name: str,
    dim: int,
    size: int,
    *,
    sigma_z: float,
    noise: float,
    seed: int,
    cfg: BenchConfig,
) -> dict:
    """Train and evaluate one (bound, dim, size) cell; returns its row."""
    # One seed per cell, so a cell reproduces on its own whatever else the grid holds.
    cell_seed = seed * 1_000_003 + 1000 * dim + size // 1000 + 7 * list(BOUNDS).index(name)
    gen = torch.Generator().manual_seed(cell_seed)
    torch.manual_seed(cell_seed)  # network initialisation
    t0 = time.perf_counter()
    data = sample_joint(size, dim, sigma_z=sigma_z, noise=noise, gen=gen)
    bound = make_bound(name, dim, dim, dim, **cfg.bound_kwargs(name))
    info = train_bound(bound, data, cfg, gen)
    # The held-out z and their (x, y) draws depend on (seed, dim) only: every bound and size
    # is scored on the same points, so the cells of a row compare paired, not by luck.
    eval_gen = torch.Generator().manual_seed(seed * 1_000_003 + 10_000_019 * dim)
    z_eval = sigma_z * torch.randn(cfg.eval_z, dim, generator=eval_gen)
    est = estimate_cmi(bound, z_eval, k=cfg.eval_k, noise=noise, gen=eval_gen)
    truth = true_cmi(z_eval, noise)
    err = est - truth
    # Table I is for sigma_z = 1, n = 0.5 only; other settings have nothing to compare with.
    papers_setting = (sigma_z, noise) == (1.0, 0.5)
    paper = PAPER_TABLE_I.get((dim, size), {}).get(name) if papers_setting else None
    rmse = float(err.pow(2).mean().sqrt())
    return {
        "bound": name,
        "dim": dim,
        "size": size,
        "true_mi": true_average_mi(dim, sigma_z=sigma_z, noise=noise),
        "rmse": rmse,
        "bias": float(err.mean()),
        "corr": float(torch.corrcoef(torch.stack([est, truth]))[0, 1]),
        "est_mi": float(est.mean()),
        "paper_rmse": paper,
        "beats_paper": None if paper is None else rmse < paper,
        "seconds": time.perf_counter() - t0,
        **info,
    }


# ----------------------------------------------------------------------------- report


def format_table(rows: Sequence[dict], bounds: Sequence[str]) -> str:
    """A markdown table laid out like Table I: per (dim, size), ours vs the paper per bound."""
    by = {(r["bound"], r["dim"], r["size"]): r for r in rows}
    dims = sorted({r["dim"] for r in rows})
    sizes = sorted({r["size"] for r in rows})
    head = "| dim | true avg MI (paper) | size | " + " | ".join(
        f"{b.upper()} ours | {b.upper()} paper" for b in bounds
    )
    lines = [head + " |", "|" + "---|" * (3 + 2 * len(bounds))]
    for d in dims:
        for i, s in enumerate(sizes):
            first = next((by[(b, d, s)] for b in bounds if (b, d, s) in by), None)
            if first is None:
                continue
            mi = f"{first['true_mi']:.4f} ({PAPER_TRUE_MI.get(d, float('nan')):.4f})" if i == 0 else ""
            cells = []
            for b in bounds:
                r = by.get((b, d, s))
                if r is None:
                    cells += ["", ""]
                    continue
                p = r["paper_rmse"]
                ours = f"{r['rmse']:.4f}"
                if p is not None and r["rmse"] < p:
                    ours = f"**{ours}**"
                cells += [ours, "" if p is None else f"{p:.4f}"]
            lines.append(f"| {d if i == 0 else ''} | {mi} | {s} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def summary(rows: Sequence[dict]) -> str:
    """Cells beaten, and the mean ratio ours/paper per bound."""
    compared = [r for r in rows if r["paper_rmse"] is not None]
    beaten = sum(r["rmse"] < r["paper_rmse"] for r in compared)
    parts = [f"beats the paper in {beaten} of {len(compared)} cells"]
    for b in dict.fromkeys(r["bound"] for r in compared):
        rs = [r["rmse"] / r["paper_rmse"] for r in compared if r["bound"] == b]
        parts.append(f"{b.upper()} RMSE / paper: mean {sum(rs) / len(rs):.2f}, max {max(rs):.2f}")
    return "; ".join(parts)


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line; defaults are the paper's grid and what made docs/mi_benchmark.md."""
    d = BenchConfig()
    p = argparse.ArgumentParser(prog="python -m empower_rl.analysis.mi_benchmark", description=__doc__.split("\n")[0])
    p.add_argument("--bounds", nargs="+", default=list(BOUNDS), choices=list(BOUNDS))
    p.add_argument("--dims", nargs="+", type=int, default=[1, 2, 3, 4])
    p.add_argument("--sizes", nargs="+", type=int, default=[20000, 40000, 60000])
    p.add_argument("--sigma-z", type=float, default=1.0)
    p.add_argument("--noise", type=float, default=0.5, help="n, the std of f")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", default=None, help="write the rows here")
    p.add_argument("--steps", type=int, default=d.steps, help="minibatch steps per training")
    p.add_argument("--batch-size", type=int, default=d.batch_size)
    p.add_argument("--lr", type=float, default=d.lr)
    p.add_argument("--negatives", type=int, default=d.negatives, help="x~ per positive (KLD/JSD)")
    p.add_argument("--hidden", nargs="+", type=int, default=None, help="hidden widths after the GLU stack, all bounds")
    p.add_argument("--glu-layers", type=int, default=d.glu_layers, help="GLU layers (0: plain MLP)")
    p.add_argument("--glu-gates", type=int, default=d.glu_gates)
    p.add_argument("--weight-decay", type=float, default=d.weight_decay)
    p.add_argument("--no-zero-init", dest="zero_init", action="store_false",
                   help="KLD/JSD critics start from PyTorch's init, not at 'no information'")
    p.add_argument("--init-gain", type=float, default=d.init_gain,
                   help="with zero init: the critic's initial output weights x this instead of zeros")
    p.add_argument("--centered", action="store_true",
                   help="with zero init: PyTorch's init minus a frozen copy of it (T starts at 'no information')")
    p.add_argument("--eval-z", type=int, default=d.eval_z, help="held-out z values")
    p.add_argument("--eval-k", type=int, default=d.eval_k, help="(x, y) draws per held-out z")
    p.add_argument("--threads", type=int, default=1, help="torch threads")
    p.add_argument("--table-from", default=None, metavar="JSON", help="print the table of a saved run; train nothing")
    return p.parse_args(argv)


def _write_json(path: str, rows: list[dict]) -> None:
    with open(path, "w") as fh:
        json.dump(rows, fh, indent=1)


def main(argv: Sequence[str] | None = None) -> list[dict]:
    """Run the grid, print the table, write JSON; returns the rows."""
    from tqdm import tqdm

    a = parse_args(argv)
    if a.table_from:
        with open(a.table_from) as fh:
            rows = json.load(fh)
        bounds = [b for b in a.bounds if any(r["bound"] == b for r in rows)]
        print(format_table(rows, bounds))
        print(f"\n{summary(rows)}; training+evaluation {sum(r['seconds'] for r in rows):.0f} s summed over cells")
        return rows
    torch.set_num_threads(a.threads)
    cfg = BenchConfig(
        steps=a.steps,
        batch_size=a.batch_size,
        lr=a.lr,
        negatives=a.negatives,
        weight_decay=a.weight_decay,
        glu_layers=a.glu_layers,
        glu_gates=a.glu_gates,
        eval_z=a.eval_z,
        eval_k=a.eval_k,
        zero_init=a.zero_init,
        init_gain=a.init_gain,
        centered=a.centered,
    )
    if a.hidden is not None:
        cfg.hidden = {b: tuple(a.hidden) for b in BOUNDS}
    cells = [(b, d, s) for d in a.dims for s in a.sizes for b in a.bounds]
    rows: list[dict] = []
    t0 = time.perf_counter()
    bar = tqdm(cells, desc="mi_benchmark", file=sys.stderr)
    for b, d, s in bar:
        bar.set_postfix_str(f"{b} d={d} n={s}")
        row = run_cell(b, d, s, sigma_z=a.sigma_z, noise=a.noise, seed=a.seed, cfg=cfg)
        # Each row carries its settings, so a JSON file says how every number was made.
        rows.append({**row, "config": {**asdict(cfg), "sigma_z": a.sigma_z, "noise": a.noise, "seed": a.seed}})
        r = rows[-1]
        tqdm.write(
            f"{b} d={d} n={s}: rmse {r['rmse']:.4f} (paper {r['paper_rmse']}) "
            f"corr {r['corr']:.3f} bias {r['bias']:+.4f} [{r['seconds']:.0f}s, best step {r['best_step']}]",
            file=sys.stderr,
        )
        if a.json:  # rewrite after every cell so an interrupted run keeps what it finished
            _write_json(a.json, rows)
    wall = time.perf_counter() - t0
    print(format_table(rows, a.bounds))
    print(f"\n{summary(rows)}; wall time {wall:.0f} s")
    if a.json:
        _write_json(a.json, rows)
    return rows


if __name__ == "__main__":
    main()
