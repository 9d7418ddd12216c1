"""One benchmark of the whole pipeline, each level side by side with the one below it.

    python -m empower_rl.analysis.bench                   # fetch_box, all sections
    python -m empower_rl.analysis.bench --sections envs collect --json bench.json

Sections (each measured in alternating rounds, medians reported, so machine noise hits all
alike; ratios are to the first row of the section):

- ``envs``: stepping ``--envs`` copies of the task in one process under random actions:
  the physics limit (``step_physics`` of each ``MjData`` from a pool of ``cores`` threads,
  which MuJoCo lets run in parallel: no observation, no TorchRL), the gymnasium backend
  (``make_env``: SyncVectorEnv + GymWrapper + transforms) and the batched backend with 1 and
  ``cores`` physics threads (the same TorchRL transforms).
- ``collect``: a TorchRL collector with the PPO policy in the loop, 3,000-frame batches, per
  collector layout (worker processes x envs x physics threads) and backend.
- ``train``: ``train.run`` end to end (PPO, the paper's settings) with ``reward=none`` and
  ``reward=empowerment_icm``, on each backend; then where a batch of the default job (PPO +
  Empowerment+ICM, batched, 2 workers) goes, from its ``perf/<phase>_s`` metrics
  (empower_rl/timing.py: collect, reward compute, reward training, policy update, other).
- ``sb3``: stable-baselines3 PPO with the same networks and sizes on the same task, from
  the gymnasium class (needs the ``bench`` extra).
- ``sac``: ``train.run`` end to end with ``algorithm=sac reward=empowerment_icm`` under each
  ``algorithm.reward_train`` schedule (``--sac-frames`` each, the first batch only stored and
  dropped), beside PPO with the same reward (the default job's algorithm); then where a SAC
  batch's time goes, read from the same runs' ``perf/*_s`` metrics (collect, reward compute,
  sampling, reward recompute, reward training, SAC's losses and steps).

    python -m empower_rl.analysis.bench --env fetch_sphere --sections sac --rounds 2 --sac-profile 100

``--sac-profile N`` then times N single updates phase by phase (SAC's step split into its
losses' forward, backward, Adam and target update).

A benchmark prints; it never asserts a time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from empower_rl.config import CONF_DIR
from empower_rl.timing import PHASES

SECTIONS = ("envs", "collect", "train", "sb3", "sac")


def env_cfg(env: str, **overrides) -> dict:
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={env}"])
    return OmegaConf.to_container(cfg.env, resolve=True) | overrides


# -- envs ------------------------------------------------------------------------------
def physics_rate(cfg: dict, n: int, threads: int, steps: int) -> float:
    """Control steps/s of ``n`` MjData of the task's model, ``step_physics`` under random
    actions from ``threads`` threads (contiguous chunks of envs), nothing else."""
    from empower_rl.batched import BatchedEnv

    env = BatchedEnv(cfg["task"], n, kwargs=cfg.get("kwargs") or {})
    env.set_seed(0)
    rng = np.random.default_rng(0)
    step, datas = env.tmpl.step_physics, env.datas
    chunks = np.array_split(np.arange(n), threads)

    def run(chunk, actions):
        for i in chunk:
            step(datas[i], actions[i])

    pool = ThreadPoolExecutor(threads)
    actions = rng.uniform(-1, 1, (steps, n, env._low.shape[0]))
    start = time.perf_counter()
    for t in range(steps):
        list(pool.map(run, chunks, [actions[t]] * threads))
    rate = n * steps / (time.perf_counter() - start)
    pool.shutdown()
    env.close()
    return rate


def rollout_rate(cfg: dict, n: int, threads: int, steps: int) -> float:
    """Control steps/s of the same ``n`` MjData advanced by ``mujoco.rollout`` (``threads``
    threads, a persistent pool): per control step, each env's full physics state read out,
    one rollout of ``n_substeps`` steps with ctrl and mocap as inputs, the final states
    written back. The states after ``mj_setState`` have no kinematics: a backend built on
    this would pay an ``mj_forward`` per env on top before it could read a site."""
    from mujoco import rollout

    from empower_rl.batched import BatchedEnv

    env = BatchedEnv(cfg["task"], n, kwargs=cfg.get("kwargs") or {})
    env.set_seed(0)
    model, datas = env.model, env.datas
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    inputs = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
    nstate, ninput = mujoco.mj_stateSize(model, spec), mujoco.mj_stateSize(model, inputs)
    substeps = getattr(env.tmpl, "n_substeps", 20)
    state, control = np.empty((n, nstate)), np.empty((n, substeps, ninput))
    thread_data = [mujoco.MjData(model) for _ in range(threads)]
    rng = np.random.default_rng(0)
    with rollout.Rollout(nthread=threads) as pool:
        start = time.perf_counter()
        for _ in range(steps):
            for i, d in enumerate(datas):
                if hasattr(env.tmpl, "apply_action"):  # the Fetch tasks: the action's mocap/servo writes
                    env.tmpl.apply_action(d, rng.uniform(-1, 1, env._low.shape[0]))
                mujoco.mj_getState(model, d, state[i], spec)
                mujoco.mj_getState(model, d, control[i, 0], inputs)
            control[:, 1:] = control[:, :1]
            out, _ = pool.rollout(model, thread_data, state, control, control_spec=inputs, nstep=substeps)
            for i, d in enumerate(datas):
                mujoco.mj_setState(model, d, out[i, -1], spec)
        rate = n * steps / (time.perf_counter() - start)
    env.close()
    return rate


def backend_rate(cfg: dict, n: int, steps: int) -> float:
    """Frames/s of ``make_env(cfg)`` stepped with random actions (resets included)."""
    from empower_rl.envs import make_env

    env = make_env(cfg, num_envs=n, seed=0)
    td = env.reset()
    shape = env.action_spec.shape
    start = time.perf_counter()
    for _ in range(steps):
        td["action"] = torch.rand(shape) * 2 - 1
        _, td = env.step_and_maybe_reset(td)
    rate = n * steps / (time.perf_counter() - start)
    env.close()
    return rate


def envs_section(env: str, n: int, steps: int, cores: int) -> dict[str, Callable[[], float]]:
    gym_cfg, bat_cfg = env_cfg(env, backend="gymnasium"), env_cfg(env, backend="batched")
    return {
        f"physics limit ({cores} threads)": lambda: physics_rate(bat_cfg, n, cores, steps),
        f"mujoco.rollout ({cores} threads)": lambda: rollout_rate(bat_cfg, n, cores, steps),
        "gymnasium backend": lambda: backend_rate(gym_cfg, n, steps),
        "batched backend, 1 thread": lambda: backend_rate(bat_cfg | {"threads": 1}, n, steps),
        f"batched backend, {cores} threads": lambda: backend_rate(bat_cfg | {"threads": cores}, n, steps),
    }


# -- collect ---------------------------------------------------------------------------
def collect_rate(env: str, overrides: list[str], batches: int) -> float:
    """Steady-state frames/s of the training collector with the PPO policy (first batch,
    the workers' start-up, excluded)."""
    from empower_rl.envs import make_collector
    from empower_rl.build import build_pieces

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={env}", "reward=none", *overrides])
    env_c, _, algorithm = build_pieces(cfg)
    col = cfg.collector
    collector = make_collector(env_c, algorithm.policy, num_envs=col.num_envs, num_workers=col.num_workers,
                               frames_per_batch=col.frames_per_batch,
                               total_frames=col.frames_per_batch * (batches + 1), seed=0)
    stamps = []
    for _ in collector:
        stamps.append(time.perf_counter())
    collector.shutdown()
    return col.frames_per_batch * (len(stamps) - 1) / (stamps[-1] - stamps[0])


def collect_section(env: str, batches: int, cores: int) -> dict[str, Callable[[], float]]:
    layouts = {
        f"gymnasium, {cores} workers x envs/{cores}": ["env.backend=gymnasium"],
        "gymnasium, 1 process": ["env.backend=gymnasium", "collector.num_workers=1"],
        f"batched, {cores} workers x envs/{cores} x 1 thread": ["env.backend=batched"],
        f"batched, 1 process x {cores} threads": ["env.backend=batched", "collector.num_workers=1",
                                                  f"env.threads={cores}"],
        "batched, 1 process x 1 thread": ["env.backend=batched", "collector.num_workers=1"],
    }
    return {name: (lambda o=o: collect_rate(env, o, batches)) for name, o in layouts.items()}


# -- train -----------------------------------------------------------------------------
def train_run(env: str, overrides: list[str], frames: int) -> tuple[float, dict[str, float]]:
    """Steady-state frames/s of ``train.run``, from its CSV, and the mean seconds per batch of
    each ``perf/<phase>_s`` metric it logged, both over the batches between its first (start-up)
    and its last (whose checkpoint comes after the work the algorithm deferred, done at once:
    ``overlap_reward_train``; a run of two batches: the last); the phases of some batches only,
    :data:`SPORADIC`: seconds each time, as ``"<phase> (each)"``."""
    import tempfile
    from pathlib import Path

    from empower_rl.train import run

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={env}", "logger=csv", "progress=false", "evaluation.every_frames=null",
                                           "checkpoint_every_frames=null", f"collector.total_frames={frames}", *overrides])
    with tempfile.TemporaryDirectory() as run_dir:
        run(cfg, run_dir=run_dir)
        perf = {path.stem: [(int(r.split(",")[0]), float(r.split(",")[1])) for r in path.read_text().split()]
                for path in (Path(run_dir) / "csv/scalars/perf").glob("*.csv")}
    first = perf["frames_per_s"][0][0]  # the first batch's step: start-up (and a SAC warm-up batch)
    last = perf["frames_per_s"][-1][0]  # the last's phases hold what a checkpoint needs done first
    per_batch = cfg.collector.frames_per_batch
    steady = [step for step, _ in perf["batch_s"] if first < step < last] or [last]
    rates = [rate for step, rate in perf.pop("frames_per_s") if step in steady]
    phases = {name.removesuffix("_s"): sum(v for step, v in rows if step in steady) / len(steady)
              for name, rows in perf.items() if name.removesuffix("_s") not in SPORADIC}
    for name in SPORADIC:  # the run's last batch writes a checkpoint: not a batch's share of one
        if times := [v for step, v in perf.get(f"{name}_s", []) if step > first]:
            phases[f"{name} (each)"] = statistics.mean(times)
    return len(rates) * per_batch / sum(per_batch / r for r in rates), phases


def train_rate(env: str, overrides: list[str], frames: int) -> float:
    """Steady-state frames/s of ``train.run`` (first batch dropped), from its CSV."""
    return train_run(env, overrides, frames)[0]


#: the ``train`` row of ``python train.py``'s defaults (PPO + Empowerment+ICM, batched, 2 workers)
DEFAULT_JOB = "PPO, reward=empowerment_icm, batched, {cores} workers x 1 thread"


def train_section(env: str, frames: int, cores: int,
                  phases: dict[str, list[dict[str, float]]]) -> dict[str, Callable[[], float]]:
    """PPO end to end per reward and layout; each run's per-phase seconds per batch are
    appended to ``phases``."""
    layouts = {
        f"gymnasium, {cores} workers": ["env.backend=gymnasium"],
        f"batched, {cores} workers x 1 thread": ["env.backend=batched", "env.threads=1"],
        f"batched, 1 process x {cores} threads": ["env.backend=batched", "collector.num_workers=1", f"env.threads={cores}"],
    }
    default = DEFAULT_JOB.format(cores=cores)
    runs: dict[str, list[str]] = {}
    for r in ("none", "empowerment_icm"):
        for name, o in layouts.items():
            row, overrides = f"PPO, reward={r}, {name}", [f"reward={r}", *o]
            if row != default:
                runs[row] = overrides
                continue
            # the default job between its reward networks trained before PPO's epochs (the old
            # order) and its update on every core
            runs[row + ", overlap_reward_train=false"] = [*overrides, "algorithm.overlap_reward_train=false"]
            runs[row] = overrides
            runs[row + f", update_threads={cores}"] = [*overrides, f"update_threads={cores}"]

    def timed(name: str, overrides: list[str]) -> float:
        rate, seconds = train_run(env, overrides, frames)
        phases.setdefault(name, []).append(seconds)
        return rate

    return {name: (lambda name=name, o=o: timed(name, o)) for name, o in runs.items()}


def sb3_section(env: str, frames: int) -> dict[str, Callable[[], float]]:
    import gymnasium as gym

    from empower_rl.analysis import throughput

    cfg = env_cfg(env)
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        algo = compose("config").algorithm
    n_envs = 8

    def make():
        import envs  # noqa: F401

        return gym.wrappers.FilterObservation(gym.make(cfg["task"]), list(cfg["policy_keys"]))

    return {f"stable-baselines3 PPO ({n_envs} envs, DummyVecEnv), reward=none": lambda: throughput.sb3(
        frames, n_envs=n_envs, n_steps=3000 // n_envs, batch_size=algo.minibatch_size, epochs=algo.epochs, make=make)}


# -- sac -------------------------------------------------------------------------------
SAC = ["algorithm=sac", "reward=empowerment_icm"]
#: the phases that run on some batches only (evaluation, checkpoint): out of a batch's total
SPORADIC = ("evaluation", "checkpoint")


def sac_section(env: str, frames: int, ppo_frames: int, phases: dict[str, list[dict[str, float]]],
                variants: list[str], overrides: list[str] = ()) -> dict[str, Callable[[], float]]:
    """SAC + Empowerment+ICM under each variant (a space-separated list of overrides, e.g.
    ``"algorithm.reward_train=batch algorithm.loss_impl=lean"``), its first batch only stored
    (``warmup_frames`` = one batch), then PPO with the same reward, each run with ``overrides``
    too; each SAC run's per-phase seconds per batch are appended to ``phases``."""
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        per_batch = compose("config", overrides=[f"env={env}", *SAC, *overrides]).collector.frames_per_batch

    def sac(name: str, variant: list[str]) -> float:
        rate, seconds = train_run(env, [*SAC, *overrides, *variant, f"algorithm.warmup_frames={per_batch}"], frames)
        phases.setdefault(name, []).append(seconds)
        return rate

    rows = {}
    for variant in variants:
        parts = variant.split()
        name = "SAC, " + ", ".join(o.removeprefix("algorithm.") for o in parts)
        rows[name] = lambda name=name, parts=parts: sac(name, parts)
    rows["PPO, reward=empowerment_icm (the default job's algorithm)"] = lambda: train_rate(
        env, ["reward=empowerment_icm", *overrides], ppo_frames)
    return rows


def sac_step_profile(env: str, updates: int) -> str:
    """Milliseconds per replay update of SAC + Empowerment+ICM (schedule ``sample``), one
    thread, its phases split finer than ``perf/*_s``: SAC's step into its losses' forward, the
    backward, Adam and the target update. One 3,000-frame batch of the SAC policy fills the
    buffer; 5 updates warm up, ``updates`` are timed."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from empower_rl.envs import make_env
    from empower_rl.build import build_pieces

    torch.manual_seed(0)
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={env}", *SAC])
    env_c, reward, sac = build_pieces(cfg)
    envs = make_env(env_c, num_envs=cfg.collector.num_envs, seed=0)
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        batch = envs.rollout(cfg.collector.frames_per_batch // cfg.collector.num_envs, sac.policy,
                             break_when_any_done=False)
    envs.close()
    sac.buffer.extend(sac.store(reward.apply(batch)))
    names = ("sample", "recompute", "reward_train", "SAC loss forward", "SAC backward", "Adam", "target update")
    seconds = dict.fromkeys(names, 0.0)
    for i in range(updates + 5):
        stamps = [time.perf_counter()]
        sample = sac.buffer.sample().to(sac.device)
        stamps.append(time.perf_counter())
        sample = sac.recompute(sample)
        stamps.append(time.perf_counter())
        sac.update_reward(sample)
        stamps.append(time.perf_counter())
        losses = sac.losses(sample)
        total = losses["loss_actor"] + losses["loss_qvalue"] + losses["loss_alpha"]
        stamps.append(time.perf_counter())
        sac.optimizer.zero_grad()
        total.backward()
        stamps.append(time.perf_counter())
        sac.optimizer.step()
        stamps.append(time.perf_counter())
        sac.target_updater.step()
        stamps.append(time.perf_counter())
        if i >= 5:
            for name, a, b in zip(names, stamps, stamps[1:]):
                seconds[name] += b - a
    whole = sum(seconds.values())
    lines = ["| phase of one update | ms | share |", "|---|---|---|"]
    lines += [f"| {name} | {1000 * v / updates:.2f} | {100 * v / whole:.0f} % |" for name, v in seconds.items()]
    lines.append(f"| one update | {1000 * whole / updates:.2f} | 100 % |")
    return "\n".join(lines)


def phase_table(phases: dict[str, list[dict[str, float]]]) -> str:
    """Seconds per collected batch of each phase that runs on every batch (empower_rl/timing.py;
    medians over the rounds), their share of its total, then the sporadic phases' seconds each."""
    columns = [p for p in PHASES if p not in SPORADIC and any(p in r for runs in phases.values() for r in runs)]
    columns.append("other")
    sporadic = [f"{p} (each)" for p in SPORADIC if any(f"{p} (each)" in r for runs in phases.values() for r in runs)]
    if any("reward_train_overlap" in r for runs in phases.values() for r in runs):  # not a phase: inside collect
        sporadic.append("reward_train_overlap")
    header = ["run", *columns, "total s/batch", *(f"{p} s" for p in sporadic)]
    rows = [header]
    for name, runs in phases.items():
        med = {k: statistics.median(r.get(k, 0.0) for r in runs) for k in (*columns, *sporadic)}
        total = sum(med[k] for k in columns)
        rows.append([name, *(f"{med[k]:.2f} ({100 * med[k] / total:.0f} %)" for k in columns), f"{total:.2f}",
                     *(f"{med[k]:.2f}" if any(k in r for r in runs) else "-" for k in sporadic)])
    lines = ["| " + " | ".join(row) + " |" for row in rows]
    lines.insert(1, "|" + "---|" * len(header))
    return "\n".join(lines)


# -- driver ----------------------------------------------------------------------------
def measure(sections: dict[str, dict[str, Callable[[], float]]], rounds: int) -> dict[str, dict[str, list[float]]]:
    results = {s: {name: [] for name in fns} for s, fns in sections.items()}
    for r in range(rounds):
        for s, fns in sections.items():
            for name, fn in fns.items():
                results[s][name].append(fn())
                print(f"round {r} {s:8s} {name}: {results[s][name][-1]:.0f} frames/s", flush=True)
    return results


def table(results: dict[str, dict[str, list[float]]], references: dict[str, str]) -> str:
    lines = ["| section | what | frames/s (median) | ratio to the reference |", "|---|---|---|---|"]
    for s, rows in results.items():
        ref = statistics.median(rows[references[s]]) if references.get(s) in rows else None
        for name, rates in rows.items():
            med = statistics.median(rates)
            ratio = f"{med / ref:.2f}" if ref else "-"
            lines.append(f"| {s} | {name} | {med:.0f} | {ratio} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m empower_rl.analysis.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="fetch_box", help="env config (conf/env)")
    parser.add_argument("--sections", nargs="+", default=list(SECTIONS), choices=SECTIONS)
    parser.add_argument("--envs", type=int, default=30, help="envs of the 'envs' section")
    parser.add_argument("--steps", type=int, default=100, help="steps per measurement of the 'envs' section")
    parser.add_argument("--batches", type=int, default=4, help="3,000-frame batches per 'collect' measurement")
    parser.add_argument("--frames", type=int, default=15000, help="frames per 'train' / 'sb3' measurement")
    parser.add_argument("--sac-frames", type=int, default=9000,
                        help="frames per 'sac' SAC measurement (the first batch is only stored, and dropped)")
    parser.add_argument("--schedules", nargs="+", default=["sample", "batch"],
                        help="algorithm.reward_train values of the 'sac' section, the first the reference")
    parser.add_argument("--sac-variants", nargs="+", metavar="OVERRIDES",
                        help="instead of --schedules: each 'sac' row's overrides, space-separated in one "
                             "argument (\"algorithm.reward_train=batch algorithm.loss_impl=lean\"), the first the reference")
    parser.add_argument("--sac-overrides", nargs="*", default=[],
                        help="config overrides of every 'sac' run (e.g. debug=tiny, for a quick check)")
    parser.add_argument("--sac-profile", type=int, default=0, metavar="UPDATES",
                        help="with 'sac': also time this many single SAC updates phase by phase")
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--rows", nargs="+", metavar="TEXT",
                        help="only the rows whose name contains one of these (the first kept is its section's reference)")
    parser.add_argument("--cores", type=int, default=os.cpu_count() or 1, help="physics threads / workers")
    parser.add_argument("--json", help="also write the raw rates here")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)  # the trainer's setting: one torch thread, no oversubscription

    builders = {
        "envs": lambda: envs_section(args.env, args.envs, args.steps, args.cores),
        "collect": lambda: collect_section(args.env, args.batches, args.cores),
        "train": lambda: train_section(args.env, args.frames, args.cores, train_phases),
        "sb3": lambda: sb3_section(args.env, args.frames),
        "sac": lambda: sac_section(args.env, args.sac_frames, args.frames, phases,
                                   args.sac_variants or [f"algorithm.reward_train={s}" for s in args.schedules],
                                   args.sac_overrides),
    }
    phases: dict[str, list[dict[str, float]]] = {}  # the sac section's runs
    train_phases: dict[str, list[dict[str, float]]] = {}  # the train section's
    sections = {s: builders[s]() for s in args.sections}
    if args.rows:
        sections = {s: {name: fn for name, fn in fns.items() if any(text in name for text in args.rows)}
                    for s, fns in sections.items()}
        sections = {s: fns for s, fns in sections.items() if fns}
    load = os.getloadavg()
    results = measure(sections, args.rounds)
    references = {s: next(iter(fns)) for s, fns in sections.items()}
    if "sb3" in results and "train" in results:  # SB3 next to our PPO with the same reward
        results["train"] |= results.pop("sb3")
    print(f"\n{args.env}, {args.rounds} rounds, load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, "
          f"at end {' '.join(f'{x:.2f}' for x in os.getloadavg())}, {os.cpu_count()} cores\n")
    print(table(results, references))
    default = DEFAULT_JOB.format(cores=args.cores)
    if jobs := {name: runs for name, runs in train_phases.items() if name.startswith(default)}:
        print(f"\nWhere a batch of the default job goes ({default}; seconds per collected batch, medians "
              "over the rounds; other: finiteness checks, weight sync, metrics, logging; the run's "
              "final checkpoint in its own column, seconds each; reward_train: with overlap_reward_train, "
              "the default, the wait for the training beside the collection):\n")
        print(phase_table(jobs))
    if phases:
        ppo = next((statistics.median(v) for k, v in results["sac"].items() if k.startswith("PPO")), None)
        if ppo:
            print("\n" + ", ".join(f"{k}: {statistics.median(v) / ppo:.3f} of PPO's rate"
                                   for k, v in results["sac"].items() if k.startswith("SAC")))
        print("\nWhere a SAC batch's time goes (seconds per collected batch, medians over the rounds; "
              "other: storing the batch, the policy's weight sync, checks, logging):\n")
        print(phase_table(phases))
    if "sac" in results and args.sac_profile:
        print(f"\nOne SAC update, reward_train=sample, {args.sac_profile} updates timed, one thread, "
              f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}:\n")
        print(sac_step_profile(args.env, args.sac_profile))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"env": args.env, "load_start": load, "load_end": os.getloadavg(), "rates": results,
                       "references": references, "sac_phases": phases,
                   "train_phases": train_phases}, f, indent=1)


if __name__ == "__main__":
    main()
