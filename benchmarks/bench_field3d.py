"""Speed of the humanoid field simulation before and after the speed settings, in one run.

*After* is the library as it stands: ``walker.DISABLED_FEATURES`` (MuJoCo's constraint islands
and collision midphase switched off), the field's drawn areas in a body of their own, and the
stand-ups' clamped servo stepping a whole agent cycle per call. *Before* rebuilds the models as
they were (no flags, the drawn areas in the world body) and steps the stand-ups one physics step
per Python call; it is the library's state before commit "field3d: faster simulation".

Measured, before and after interleaved round by round so that the machine's load falls on both:

1. **open ground**: chained random options of the calibrated gait on the open floor
   (``measure.Walker``; after a fall the robot is placed standing again), simulated seconds per
   wall-clock second and per CPU second;
2. **field task**: ``HumanoidField`` with uniformly random actions (walls, falls and physical
   stand-ups included), simulated seconds (stand-ups included) per wall and CPU second, falls
   per option, stand-up attempts, successes and assisted stand-ups;
3. **gait statistics**: ``report.open_ground``'s chained random options with physical stand-ups
   after falls (by default the gait report's 5 chains of 100 options and its seed), per gait the
   mean and sd of the displacement along and across the gait's direction, the mean absolute turn
   and the fall rate, before and after, on the same random sequences;
4. **stand-ups**: dropped on the back, front or a side (``standup.drop_lying``, as in
   ``report.standup_trials``; before and after interleaved trial by trial, ``get_up`` timed) and
   ``report.push_trials``; success rates before and after.

Also reports whether before and after produced bit-identical states. Prints only; writes
nothing. Run with one process: ``python benchmarks/bench_field3d.py`` (``--help``; ``--quick``
for a short run).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import platform
import time
from collections.abc import Iterator

import mujoco
import numpy as np

from hrl.envs.field3d import arena, measure, report, sim, standup, walker
from hrl.envs.field3d import gait as gait_lib
from hrl.envs.field3d.env import HumanoidField, HumanoidFieldConfig

VARIANT = "calibrated"
SETTINGS = ("before", "after")


# ----------------------------------------------------------------------------- the old settings
def _run_clamped_before(model, data, targets, actuators, qpos_indices,
                        velocity_limit=walker.VELOCITY_LIMIT, gamma=walker.SERVO_GAMMA,
                        cycle=sim.AGENT_CYCLE, on_step=None):
    """``sim.run_clamped`` as it was: one ``mj_step`` per Python call."""
    limit = velocity_limit / gamma
    every = max(1, int(round(cycle / model.opt.timestep)))
    for k, target in enumerate(np.asarray(targets, float)):
        if k % every == 0:
            angle = data.qpos[qpos_indices]
            data.ctrl[actuators] = angle + np.clip(target - angle, -limit, limit)
        mujoco.mj_step(model, data)
        if on_step is not None:
            on_step()


_build_field = arena.build_field


def _build_field_before(config=None, walker_config=None):
    """The field as it was: the drawn areas (non-colliding geoms) in the world body."""
    root = _build_field(config, walker_config)
    markings = root.find("body", "markings")
    if markings is not None:
        for geom in list(markings.geom):
            attributes = dict(geom.get_attributes())
            geom.remove()
            root.worldbody.add("geom", **attributes)
        markings.remove()
    return root


@contextlib.contextmanager
def settings(name: str) -> Iterator[None]:
    """Models built and stand-ups run inside this use the ``name`` settings."""
    if name == "after":
        yield
        return
    saved = walker.DISABLED_FEATURES, arena.build_field, sim.run_clamped
    walker.DISABLED_FEATURES = ()
    arena.build_field = _build_field_before
    sim.run_clamped = _run_clamped_before
    try:
        yield
    finally:
        walker.DISABLED_FEATURES, arena.build_field, sim.run_clamped = saved


def describe(model: mujoco.MjModel) -> str:
    """The model's solver settings and sizes, one line."""
    o = model.opt
    flags = [n for n, v in mujoco.mjtDisableBit.__members__.items()
             if n != "mjNDISABLE" and o.disableflags & int(v)]
    return (f"solver {mujoco.mjtSolver(o.solver).name}, cone {mujoco.mjtCone(o.cone).name}, "
            f"jacobian {mujoco.mjtJacobian(o.jacobian).name}, iterations {o.iterations}, "
            f"ls_iterations {o.ls_iterations}, tolerance {o.tolerance:g}, noslip "
            f"{o.noslip_iterations}, disabled {flags or 'none'}; nbody {model.nbody}, "
            f"ngeom {model.ngeom}, nv {model.nv}, dt {o.timestep:.6f}")


# ----------------------------------------------------------------------------- 1. open ground
def open_ground_speed(rounds: int, options: int, seed: int) -> dict:
    """Chained random options, before and after interleaved round by round."""
    body, params = walker.walker_config(VARIANT), gait_lib.gait_parameters(VARIANT)
    walkers = {}
    for name in SETTINGS:
        with settings(name):
            walkers[name] = measure.Walker(body, params)
    rng = np.random.default_rng(seed)
    times = {n: [] for n in SETTINGS}
    identical = True
    for r in range(rounds):
        gaits = measure.random_sequence(rng, options)
        heading = float(rng.uniform(-np.pi, np.pi))
        ends = {}
        for name in (SETTINGS if r % 2 else SETTINGS[::-1]):
            w = walkers[name]
            w.stand((0.0, 0.0), heading)
            wall, cpu = time.perf_counter(), time.process_time()
            for g in gaits:
                if w.option(g).fell:
                    x, y, h = w.pose()
                    w.stand((x, y), h)
            times[name].append((time.perf_counter() - wall, time.process_time() - cpu))
            ends[name] = sim.get_state(w.model, w.data)
        identical &= bool(np.array_equal(ends["before"], ends["after"]))
    simulated = options * gait_lib.OPTION_DURATION
    return {"models": {n: describe(w.model) for n, w in walkers.items()},
            "simulated": simulated * rounds, "times": times, "per_round": simulated,
            "identical": identical}


# ----------------------------------------------------------------------------- 2. field task
def field_speed(options: int, chunk: int, seed: int) -> dict:
    """Random actions in the field task; the two envs advance chunk by chunk, interleaved."""
    config = HumanoidFieldConfig(variant=VARIANT)
    envs, rngs, stats, times = {}, {}, {}, {}
    for name in SETTINGS:
        with settings(name):
            envs[name] = HumanoidField(seed=seed, config=config)
        envs[name].reset()
        rngs[name] = np.random.default_rng(seed + 1)
        stats[name] = dict(options=0, sim_seconds=0.0, falls=0, attempts=0, standups=0,
                           assisted=0, episodes=0)
        times[name] = []
    poses_equal = True

    def close_run(name):
        env, s = envs[name], stats[name]
        s["sim_seconds"] += env.sim_time
        s["falls"] += env.falls
        s["attempts"] += env.standup_attempts
        s["standups"] += env.standups
        s["assisted"] += env.assisted_standups
        s["episodes"] += 1

    done = 0
    r = 0
    while done < options:
        n = min(chunk, options - done)
        poses = {}
        for name in (SETTINGS if r % 2 else SETTINGS[::-1]):
            env, rng = envs[name], rngs[name]
            with settings(name):
                wall, cpu, start = time.perf_counter(), time.process_time(), env.sim_time
                simulated = 0.0
                for _ in range(n):
                    step = env.step(int(rng.integers(4)))
                    if step.last():
                        simulated += env.sim_time - start
                        close_run(name)
                        env.reset()
                        start = 0.0
                simulated += env.sim_time - start
                times[name].append((time.perf_counter() - wall, time.process_time() - cpu,
                                    simulated))
            stats[name]["options"] += n
            poses[name] = sim.get_state(env._model, env._data)  # noqa: SLF001
        poses_equal &= bool(np.array_equal(poses["before"], poses["after"]))
        done += n
        r += 1
    for name in SETTINGS:
        close_run(name)
    return {"models": {n: describe(e._model) for n, e in envs.items()},  # noqa: SLF001
            "stats": stats, "times": times, "identical": poses_equal}


# ----------------------------------------------------------------------------- 3. gait stats
def gait_statistics(chains: int, options: int, seed: int) -> dict:
    """``report.open_ground`` before and after on the same random sequences."""
    out = {}
    for name in SETTINGS:
        with settings(name):
            records, falls = report.open_ground(VARIANT, np.random.default_rng([seed, 1]),
                                                chains, options)
        out[name] = (records, falls)
    return out


def stand_up_trials(seed: int, trials: int, pushes: int) -> dict:
    """Dropped stand-ups (before and after interleaved trial by trial, timed) and pushed ones."""
    body, params = walker.walker_config(VARIANT), gait_lib.gait_parameters(VARIANT)
    stance = gait_lib.stance_deg(params)
    walkers = {}
    for name in SETTINGS:
        with settings(name):
            walkers[name] = measure.Walker(body, params)
    rows = {n: [] for n in SETTINGS}
    times = {n: [0.0, 0.0, 0.0] for n in SETTINGS}  # wall, CPU, simulated seconds of get_up
    for i, side in enumerate(("back", "front", "side")):
        for trial in range(trials):
            for name in (SETTINGS if trial % 2 else SETTINGS[::-1]):
                w = walkers[name]
                rng = np.random.default_rng([seed, 2, i, trial])
                with settings(name):
                    standup.drop_lying(w.model, w.data, rng, side, stance)
                    wall, cpu = time.perf_counter(), time.process_time()
                    result = standup.get_up(w.model, w.data, stance)
                    times[name][0] += time.perf_counter() - wall
                    times[name][1] += time.process_time() - cpu
                times[name][2] += result.seconds
                rows[name].append({"start": f"dropped on {side}", "side": result.side,
                                   "turns": result.turns, "success": result.success,
                                   "seconds": result.seconds})
    for name in SETTINGS:
        with settings(name):
            rows[name] += report.push_trials(VARIANT, np.random.default_rng([seed, 3]),
                                             falls=pushes)
    return {"rows": rows, "times": times}


# ----------------------------------------------------------------------------- printing
def speed_line(label: str, simulated: float, times: list[tuple]) -> tuple[float, float]:
    wall = sum(t[0] for t in times)
    cpu = sum(t[1] for t in times)
    print(f"  {label:<7} {simulated:8.0f} sim s  wall {wall:7.2f} s -> {simulated / wall:6.1f}x"
          f"   CPU {cpu:7.2f} s -> {simulated / cpu:6.1f}x")
    return simulated / wall, simulated / cpu


def print_speeds(title: str, simulated: dict, times: dict, paired: list[float]) -> None:
    print(f"\n{title}")
    result = {n: speed_line(n, simulated[n], times[n]) for n in SETTINGS}
    print(f"  after / before: wall {result['after'][0] / result['before'][0]:.3f}x, "
          f"CPU {result['after'][1] / result['before'][1]:.3f}x; median of the rounds' CPU "
          f"ratios {np.median(paired):.3f}x (quartiles {np.quantile(paired, 0.25):.3f}–"
          f"{np.quantile(paired, 0.75):.3f}, {len(paired)} rounds)")


def print_gait_table(stats: dict) -> None:
    summaries = {n: measure.summarise(stats[n][0]) for n in SETTINGS}
    print("\nGait statistics on open ground (report.open_ground; options that fell excluded "
          "from along/across/turn)")
    print(f"  {'gait':<9}{'setting':<8}{'n':>5}{'along mean':>12}{'sd':>8}{'across mean':>13}"
          f"{'sd':>8}{'|turn| deg':>12}{'falls':>8}")
    for g in gait_lib.GAIT_NAMES:
        for n in SETTINGS:
            s = summaries[n]
            print(f"  {g:<9}{n:<8}{s[f'{g}_n']:>5}{s[f'{g}_along_mean']:>12.4f}"
                  f"{s[f'{g}_along_sd']:>8.4f}{s[f'{g}_across_mean']:>13.4f}"
                  f"{s[f'{g}_across_sd']:>8.4f}{s[f'{g}_abs_turn_mean']:>12.2f}"
                  f"{s[f'{g}_fall_rate']:>8.3f}")
        b, a = summaries["before"], summaries["after"]
        rate, count = b[f"{g}_fall_rate"], b[f"{g}_n"]
        binomial = np.sqrt(max(rate, 1.0 / count) * (1 - rate) / count)
        print(f"  {'':<9}{'diff':<8}{'':>5}"
              f"{(a[f'{g}_along_mean'] - b[f'{g}_along_mean']) / b[f'{g}_along_sd']:>11.2f}σ"
              f"{'':>8}"
              f"{(a[f'{g}_across_mean'] - b[f'{g}_across_mean']) / b[f'{g}_across_sd']:>12.2f}σ"
              f"{'':>8}{a[f'{g}_abs_turn_mean'] - b[f'{g}_abs_turn_mean']:>+12.2f}"
              f"{a[f'{g}_fall_rate'] - b[f'{g}_fall_rate']:>+8.3f} (binomial sd {binomial:.3f})")
    for n in SETTINGS:
        falls = stats[n][1]
        ok = sum(r["success"] for r in falls)
        print(f"  {n}: fall rate {summaries[n]['fall_rate']:.4f} over "
              f"{len(stats[n][0])} options; stand-up attempts after those falls {len(falls)}, "
              f"successful {ok}")
    same = [dataclasses.astuple(r) for r in stats["before"][0]] == [
        dataclasses.astuple(r) for r in stats["after"][0]]
    print(f"  the option records before and after are {'identical' if same else 'different'}")
    stored = report.DATA_DIR / f"options_{VARIANT}.csv"
    if stored.exists():
        rows = report.read_csv(stored)
        for n in SETTINGS:
            records = stats[n][0][:len(rows)]
            close = all(
                r.gait == row["gait"] and str(r.fell) == str(row["fell"])
                and np.allclose([r.along, r.across, r.turn],
                                [row["along"], row["across"], row["turn"]], rtol=0, atol=1e-9)
                for r, row in zip(records, rows[:len(records)], strict=True))
            print(f"  {n}: its first {len(records)} records "
                  f"{'match' if close else 'do not match'} {stored.name} (today's gait report, "
                  f"{len(rows)} options; they match only with the report's seed, chains and "
                  f"options)")


def print_standups(result: dict) -> None:
    rows, times = result["rows"], result["times"]
    print("\nStand-ups (one attempt each: dropped on the back, front or a side as in "
          "report.standup_trials; pushed while walking, report.push_trials)")
    for start in dict.fromkeys(r["start"] for r in rows["before"]):
        parts = []
        for n in SETTINGS:
            sel = [r for r in rows[n] if r["start"] == start]
            parts.append(f"{n} {sum(r['success'] for r in sel)}/{len(sel)}")
        print(f"  {start:<22} " + ", ".join(parts))
    same = [tuple(sorted(r.items())) for r in rows["before"]] == [
        tuple(sorted(r.items())) for r in rows["after"]]
    print(f"  the stand-up rows before and after are {'identical' if same else 'different'}")
    for n in SETTINGS:
        wall, cpu, simulated = times[n]
        print(f"  {n:<7} dropped stand-ups (get_up only): {simulated:6.0f} sim s, wall "
              f"{simulated / wall:6.1f}x, CPU {simulated / cpu:6.1f}x")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=10,
                    help="open-ground timing rounds (default %(default)s)")
    ap.add_argument("--round-options", type=int, default=20,
                    help="options per open-ground round and setting (default %(default)s)")
    ap.add_argument("--field-options", type=int, default=300,
                    help="field-task options per setting (default %(default)s)")
    ap.add_argument("--chunk", type=int, default=25,
                    help="field-task options per interleaved chunk (default %(default)s)")
    ap.add_argument("--chains", type=int, default=report.REPORT_CHAINS,
                    help="gait-statistics chains (default %(default)s)")
    ap.add_argument("--options", type=int, default=report.REPORT_OPTIONS,
                    help="options per gait-statistics chain (default %(default)s)")
    ap.add_argument("--standup-trials", type=int, default=report.STANDUP_TRIALS,
                    help="dropped stand-up trials per side (default %(default)s)")
    ap.add_argument("--pushes", type=int, default=report.PUSH_FALLS,
                    help="pushed falls to stand up from (default %(default)s)")
    ap.add_argument("--seed", type=int, default=report.REPORT_SEED,
                    help="seed of everything (default: the gait report's, %(default)s)")
    ap.add_argument("--quick", action="store_true", help="a short run (fewer of everything)")
    args = ap.parse_args(argv)
    if args.quick:
        args.rounds, args.round_options, args.field_options = 4, 10, 60
        args.chains, args.options, args.standup_trials, args.pushes = 2, 100, 4, 6
    print(f"bench_field3d: {platform.node()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}, mujoco {mujoco.__version__}, python "
          f"{platform.python_version()}")

    ground = open_ground_speed(args.rounds, args.round_options, args.seed)
    for n in SETTINGS:
        print(f"  {n} model (open ground): {ground['models'][n]}")
    paired = [b[1] / a[1] for b, a in zip(ground["times"]["before"], ground["times"]["after"],
                                          strict=True)]
    print_speeds(f"(a) Open ground, {args.rounds} rounds of {args.round_options} chained random "
                 f"options per setting (states after each round "
                 f"{'identical' if ground['identical'] else 'different'} before/after)",
                 {n: ground["simulated"] for n in SETTINGS}, ground["times"], paired)

    field = field_speed(args.field_options, args.chunk, args.seed)
    for n in SETTINGS:
        print(f"  {n} model (field): {field['models'][n]}")
    simulated = {n: sum(t[2] for t in field["times"][n]) for n in SETTINGS}
    paired = [(b[1] / b[2]) / (a[1] / a[2]) for b, a in
              zip(field["times"]["before"], field["times"]["after"], strict=True)]
    print_speeds(f"(b) Field task, {args.field_options} random actions per setting in chunks of "
                 f"{args.chunk} (states after each chunk "
                 f"{'identical' if field['identical'] else 'different'} before/after)",
                 simulated, field["times"], paired)
    for n in SETTINGS:
        s = field["stats"][n]
        print(f"  {n:<7} runs {s['episodes']}, falls {s['falls']} ({s['falls'] / s['options']:.3f}"
              f" per option), stand-up attempts {s['attempts']}, successful {s['standups']}, "
              f"assisted {s['assisted']}, sim s {s['sim_seconds']:.1f}")

    print_gait_table(gait_statistics(args.chains, args.options, args.seed))
    print_standups(stand_up_trials(args.seed, args.standup_trials, args.pushes))


if __name__ == "__main__":
    main()
