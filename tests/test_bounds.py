"""The MI bounds: their contract, and that each one tracks a known conditional MI."""

from __future__ import annotations

import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest
import torch

from empower_rl.analysis import mi_benchmark as mb
from empower_rl.bounds import BOUNDS, JSDBound, KLDBound, MIBound, VLBBound, make_bound
from empower_rl.moments import RunningMoments
from empower_rl.nets import GLUStack, glu_mlp, mlp

SMALL = {"hidden": (32,), "glu_layers": 1, "glu_gates": 32}


def _batch(b: int = 16, d: int = 2, seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    return mb.sample_joint(b, d, sigma_z=1.0, noise=0.5, gen=gen)


# ----------------------------------------------------------------------------- contract


@pytest.mark.parametrize("name", list(BOUNDS))
def test_loss_and_pointwise_contract(name):
    x, y, z = _batch(16, 2)
    bound = make_bound(name, 2, 2, 2, **SMALL)
    assert isinstance(bound, MIBound)
    neg = mb.sample_x(z, torch.Generator().manual_seed(1), 3)  # [M, B, d]
    loss = bound.loss(x, y, z, log_px=mb.log_px(x, z), x_neg=neg)
    assert loss.shape == () and torch.isfinite(loss)
    loss.backward()
    assert all(p.grad is not None for p in bound.parameters())
    pw = bound.pointwise(x, y, z, log_px=mb.log_px(x, z))
    assert pw.shape == (16,)
    # [K, B, d] draws per z average to one value per z
    xk, zk = neg, z
    yk = mb.sample_y(xk, zk.expand_as(xk), 0.5, torch.Generator().manual_seed(2))
    assert bound.conditional_mi(xk, yk, zk, log_px=mb.log_px(xk, zk)).shape == (16,)


def test_what_each_bound_needs_from_the_caller():
    x, y, z = _batch(4, 1)
    with pytest.raises(ValueError, match="log_px"):
        VLBBound(1, 1, 1, **SMALL).pointwise(x, y, z)
    for cls in (KLDBound, JSDBound):
        with pytest.raises(ValueError, match="x_neg"):
            cls(1, 1, 1, **SMALL).loss(x, y, z)
    with pytest.raises(ValueError, match="built for 3"):
        JSDBound(1, 1, 3, **SMALL).pointwise(x, y, z)
    with pytest.raises(ValueError, match="choose one of vlb, kld, jsd"):
        make_bound("jds", 1, 1, 1)


def test_losses_are_the_papers_formulas():
    x, y, z = _batch(8, 1)
    xn = mb.sample_x(z, torch.Generator().manual_seed(3))
    jsd, kld = JSDBound(1, 1, 1, **SMALL), KLDBound(1, 1, 1, **SMALL)
    tp, tn = jsd.critic(x, y, z), jsd.critic(xn, y, z)
    sp = torch.nn.functional.softplus
    want = sp(-tp).mean() + sp(tn).mean() - math.log(4)
    torch.testing.assert_close(jsd.loss(x, y, z, x_neg=xn), want)
    torch.testing.assert_close(jsd.pointwise(x, y, z), tp)
    tp, tn = kld.critic(x, y, z), kld.critic(xn, y, z)
    torch.testing.assert_close(kld.loss(x, y, z, x_neg=xn), -(tp.mean() - torch.exp(tn - 1).mean()))
    torch.testing.assert_close(kld.pointwise(x, y, z), tp - 1)  # T* = 1 + log ratio
    vlb = VLBBound(1, 1, 1, **SMALL)
    lp = mb.log_px(x, z)
    torch.testing.assert_close(vlb.pointwise(x, y, z, log_px=lp), vlb.log_q(x, y, z) - lp)
    torch.testing.assert_close(vlb.loss(x, y, z), -vlb.log_q(x, y, z).mean())


@pytest.mark.parametrize("name", list(BOUNDS))
def test_state_dict_round_trip(name):
    x, y, z = _batch(32, 2)
    a = make_bound(name, 2, 2, 2, **SMALL)
    a.update_normalizer(x, y, z)
    opt = torch.optim.Adam(a.parameters(), lr=1e-2)
    a.loss(x, y, z, log_px=mb.log_px(x, z), x_neg=mb.sample_x(z, torch.Generator())).backward()
    opt.step()
    b = make_bound(name, 2, 2, 2, **SMALL)
    b.load_state_dict(a.state_dict())
    lp = mb.log_px(x, z)
    torch.testing.assert_close(a.pointwise(x, y, z, log_px=lp), b.pointwise(x, y, z, log_px=lp))


def test_paper_default_networks():
    # appendix "Empowerment Implementation": GLU 4 x 256 then (128, 64); T (512, 512, 216, 128, 64, 32)
    vlb, jsd = VLBBound(4, 12, 25), JSDBound(4, 12, 25)
    glu = [m for m in vlb.net.modules() if isinstance(m, GLUStack)]
    assert len(glu) == 1 and len(glu[0].net) == 8 and glu[0].out_dim == 256
    widths = [m.out_features for m in jsd.net.modules() if isinstance(m, torch.nn.Linear)]
    assert widths == [512, 512, 216, 128, 64, 32, 1]


def test_nets_shapes_and_running_norm_pools_exactly():
    assert mlp(3, 2, (8, 4))(torch.zeros(5, 3)).shape == (5, 2)
    assert glu_mlp(3, 2, glu_layers=2, glu_gates=8, hidden=(4,))(torch.zeros(5, 3)).shape == (5, 2)
    h = torch.randn(100, 3) * torch.tensor([1.0, 10.0, 100.0]) + 5
    once, parts = RunningMoments(3), RunningMoments(3)
    once.update(h)
    for chunk in h.split(7):
        parts.update(chunk)
    torch.testing.assert_close(once(h), parts(h))
    torch.testing.assert_close(once(h).mean(0), torch.zeros(3), atol=1e-5, rtol=0)
    torch.testing.assert_close(once(h).std(0, unbiased=False), torch.ones(3), atol=1e-4, rtol=0)


# ----------------------------------------------------------------------------- the known MI


def test_true_mi_matches_the_papers_table():
    for d, want in mb.PAPER_TRUE_MI.items():
        assert mb.true_average_mi(d, sigma_z=1.0, noise=0.5) == pytest.approx(want, abs=2e-3)
    z = torch.tensor([[-1.0, 0.5], [2.0, 0.0]])
    want = torch.tensor([0.5 * math.log(2.0), 0.5 * math.log(17.0)])
    torch.testing.assert_close(mb.true_cmi(z, 0.5), want)


def _tracking_run(name: str, seed: int = 0):
    """Train a small bound on d=1 and return (estimate, truth, MC std error) on held-out z."""
    cfg = mb.BenchConfig(
        steps=1200, eval_every=200, batch_size=128, lr=3e-3, negatives=2, glu_layers=1,
        glu_gates=64, hidden={b: (64,) for b in BOUNDS},
    )
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    data = mb.sample_joint(6000, 1, sigma_z=1.0, noise=0.5, gen=gen)
    bound = make_bound(name, 1, 1, 1, **cfg.bound_kwargs(name))
    mb.train_bound(bound, data, cfg, gen)
    # held-out z on a grid inside the data's bulk, K draws of (x, y) each
    z = torch.linspace(-1.5, 2.0, 24).unsqueeze(-1)
    k = 1024
    xs = mb.sample_x(z, gen, k)
    ys = mb.sample_y(xs, z.expand_as(xs), 0.5, gen)
    zz = z.expand(k, *z.shape).reshape(-1, 1)
    with torch.no_grad():
        pw = bound.pointwise(xs.reshape(-1, 1), ys.reshape(-1, 1), zz, log_px=mb.log_px(xs, z).reshape(-1))
    pw = pw.reshape(k, -1)
    return pw.mean(0), mb.true_cmi(z, 0.5), pw.std(0) / math.sqrt(k)


@pytest.mark.parametrize("name", list(BOUNDS))
def test_pointwise_estimate_tracks_the_true_mi(name):
    """Measured (issue 10) over seeds 0-7 (data, init, held-out draws), one thread:
    correlation with the truth VLB 0.9987-0.9998, KLD 0.9976-0.9993, JSD 0.9977-0.9995;
    RMSE VLB 0.010-0.029, KLD 0.022-0.076, JSD 0.024-0.083 nats (the true MI spans 0-1.42 nats)."""
    est, truth, _ = _tracking_run(name)
    corr = torch.corrcoef(torch.stack([est, truth]))[0, 1]
    assert corr > 0.99, f"{name}: correlation {corr:.4f} with the true I(X;Y|Z=z)"
    rmse = (est - truth).pow(2).mean().sqrt()
    assert rmse < 0.15, f"{name}: RMSE {rmse:.3f} nats"


def test_vlb_does_not_exceed_the_truth():
    """Measured over seeds 0-7: the largest excess over truth + 4 SE is -0.014..-0.005
    (never above the truth), the mean sits 0.040-0.058 under its allowance."""
    est, truth, se = _tracking_run("vlb", seed=1)
    # A lower bound for each z: allow Monte Carlo noise (4 standard errors) and no more.
    excess = est - truth - 4 * se - 1e-3
    assert (excess <= 0).all(), f"VLB above the truth at z index {excess.argmax()}: {excess.max():.4f}"
    assert est.mean() <= truth.mean() + 2 * se.pow(2).mean().sqrt()


# ----------------------------------------------------------------------------- the CLI


def test_benchmark_cli_writes_rows_and_table(tmp_path: Path):
    out = tmp_path / "rows.json"
    argv = ["--dims", "1", "--sizes", "800", "--steps", "30", "--eval-z", "8", "--eval-k", "16",
            "--glu-layers", "1", "--glu-gates", "16", "--hidden", "16", "--json", str(out)]
    buf = io.StringIO()
    with redirect_stdout(buf), redirect_stderr(io.StringIO()):
        rows = mb.main(argv)
    saved = json.loads(out.read_text())
    assert isinstance(saved, list) and len(saved) == len(rows) == 3
    for r in saved:
        assert {"bound", "dim", "size", "true_mi", "rmse"} <= set(r)
        assert math.isfinite(r["rmse"])
    assert "| dim | true avg MI" in buf.getvalue()
    buf = io.StringIO()
    with redirect_stdout(buf):
        again = mb.main(["--table-from", str(out)])
    assert again == saved and "of 0 cells" in buf.getvalue()  # size 800 is not in Table I


def test_docstring_examples_run():
    import doctest

    import empower_rl.bounds
    import empower_rl.nets

    for mod in (empower_rl.bounds, empower_rl.nets):
        res = doctest.testmod(mod)
        assert res.failed == 0 and res.attempted > 0, mod.__name__


# ----------------------------------------------------------------------------- held-out settings


def _held_out_jsd_rmse(seed: int, **start) -> float:
    """JSD's RMSE on a setting of our own, not Table I's (d=3, sigma_z=1.5, n=0.3, 10,000
    samples, 1,500 steps): a regression of the bound that Table I's cells would not show."""
    cfg = mb.BenchConfig(steps=1500, eval_every=250, eval_z=128, eval_k=1024, **start)
    return mb.run_cell("jsd", 3, 10000, sigma_z=1.5, noise=0.3, seed=seed, cfg=cfg)["rmse"]


@pytest.mark.slow
def test_held_out_setting_a_centered_critic_is_as_accurate_as_pytorch_init_and_a_zeroed_one_is_not():
    """Measured over seeds 0-4 (one thread; true MI 1.99 nats): RMSE with PyTorch's init
    0.46-0.60, centered 0.47-0.66, zeroed output layer 0.71-1.21 (paired by seed, zeroed minus
    centered 0.17-0.55). Issue 26 found zero_init had doubled the held-out RMSE unnoticed."""
    centered = _held_out_jsd_rmse(0, zero_init=True, centered=True)
    default = _held_out_jsd_rmse(0, zero_init=False)
    zeroed = _held_out_jsd_rmse(0, zero_init=True)
    assert default < 0.8 and centered < 0.8, (default, centered)
    assert zeroed > centered + 0.05, (zeroed, centered)
