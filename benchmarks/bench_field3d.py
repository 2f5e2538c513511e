"""Speed of the humanoid field simulation before and after the speed settings, in one run.

*After* is the library as it stands: ``walker.DISABLED_FEATURES`` (MuJoCo's constraint islands
and collision midphase switched off), the field's drawn areas in a body of their own, and the
stand-ups' clamped servo stepping a whole agent cycle per call. *Before* rebuilds the models as
they were (no flags, the drawn areas in the world body) and steps the stand-ups one physics step
per Python call; it is the library's state before commit "field3d: faster simulation". Every
stand, option and stand-up goes through :class:`hrl.envs.field3d.body.Body`, and the gait
statistics and stand-ups run the measurements' own tasks (``hrl/jobs/field3d/report.py``).

Measured, before and after interleaved round by round so that the machine's load falls on both:

1. **open ground**: chained random options of the calibrated gait on the open floor
   (``measure.chained_options`` on ``Body.variant``; after a fall the robot is placed standing
   where it lies), simulated seconds (the body's clock: each chain's half-second stance
   included, fallen options cut short) per wall-clock second and per CPU second;
2. **field task**: ``HumanoidField`` with uniformly random actions (walls, falls and physical
   stand-ups included), simulated seconds (stand-ups included) per wall and CPU second, falls
   per option, stand-up attempts, successes and assisted stand-ups;
3. **gait statistics**: the calibrated variant's chains of the ``field3d-open-ground``
   measurement (``report.OpenGround``: random options from a random heading, physical
   recoveries after falls; by default its 5 chains of 100 options and its seed), before and
   after interleaved chain by chain; per gait the mean and sd of the displacement along and
   across the gait's direction, the mean absolute turn and the fall rate, and the recoveries;
4. **stand-ups**: dropped on the back, front or a side (``standup.drop_lying`` then
   ``Body.get_up``, drawn as the ``field3d-standups`` measurement draws its calibrated groups;
   before and after interleaved trial by trial, ``get_up`` timed) and pushed while walking
   (``report.Standups``' push group); success rates before and after.

Also reports whether before and after produced bit-identical states and rows, and compares the
gait statistics' rows (every column: the option's along, across, turn and fall, and the
recovery after it) and the stand-ups' rows with the cached ``field3d-open-ground`` and
``field3d-standups`` results (``store.load_runs``). Those are like for like only with the
measurements' seed and options per chain (the defaults; ``--quick`` keeps them and runs the
first chains and the first trials of each group); otherwise, or if the cache cannot be used
(missing, or made by other code), the comparison is skipped and the reason printed. Prints
only; writes nothing. Run with one process: ``python benchmarks/bench_field3d.py``
(``--help``; ``--quick`` for a short run).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import os
import platform
import time
from collections.abc import Iterator

import mujoco
import numpy as np
import pandas as pd

from hrl.engine import disk, store
from hrl.envs.field3d import arena, sim, standup, walker
from hrl.envs.field3d.body import Body
from hrl.envs.field3d.config import HumanoidFieldConfig
from hrl.envs.field3d.env import HumanoidField
from hrl.jobs.field3d import measure, report
from hrl.registry.field3d import MEASUREMENTS

VARIANT = "calibrated"
SETTINGS = ("before", "after")
#: The variant's index in the measurements' tasks (it picks their random streams).
VARIANT_INDEX = report.VARIANTS.index(VARIANT)
#: The cached measurements the gait statistics and the stand-ups are compared with.
OPEN_GROUND, STANDUPS = "field3d-open-ground", "field3d-standups"
#: The measurements' defaults (the bench's, too).
OPEN_GROUND_TASK = report.OpenGround()
STANDUPS_TASK = report.Standups()
#: The dropped groups of the calibrated variant ((group index, side, trials)) and its push
#: group (index, falls) in the stand-ups measurement.
DROP_GROUPS = tuple((g, start, count) for g, (motions, start, count)
                    in enumerate(STANDUPS_TASK.groups) if motions == "adapted" and start != "push")
PUSH_GROUP = next((g, count) for g, (motions, start, count) in enumerate(STANDUPS_TASK.groups)
                  if motions == "adapted" and start == "push")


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


def order(i: int) -> tuple[str, ...]:
    """The settings in the order of round ``i`` (alternating, so neither always runs first)."""
    return SETTINGS if i % 2 else SETTINGS[::-1]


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


# ----------------------------------------------------------------------------- the cache
def cached_rows(name: str, task, seed: int, options: int | None = None
                ) -> tuple[pd.DataFrame | None, str]:
    """The cached rows of measurement ``name``, or None and why they cannot be compared.

    Like for like only if the bench draws as the cached task did: its seed (and, for the open
    ground, its options per chain).
    """
    if seed != task.seed:
        return None, f"--seed {seed} is not the measurement's {task.seed}"
    if options is not None and options != task.options:
        return None, f"--options {options} is not the measurement's {task.options} per chain"
    try:
        runs = store.load_runs(name)
    except (disk.CacheError, FileNotFoundError) as err:
        reason = str(err).splitlines()
        return None, " ".join(line.strip() for line in reason[1:] or reason)
    if MEASUREMENTS[name].task != task:
        return None, f"the registry's {name} is not the task the bench runs"
    return runs, ""


def _reparsed(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` as the cache would give it back (written as CSV, read again)."""
    return pd.read_csv(io.StringIO(frame.to_csv(index=False)))


def same_rows(ours: pd.DataFrame, cached: pd.DataFrame) -> bool:
    """Whether ``ours`` holds the cached rows: the same columns and values (floats to 1e-9)."""
    cached = cached.drop(columns=["seed", "run"])
    if list(cached.columns) != list(ours.columns) or len(cached) != len(ours):
        return False
    a, b = _reparsed(ours), _reparsed(cached)
    for column in a.columns:
        x, y = a[column], b[column]
        if pd.api.types.is_numeric_dtype(x) and pd.api.types.is_numeric_dtype(y):
            if not np.allclose(x.to_numpy(float), y.to_numpy(float), rtol=0, atol=1e-9,
                               equal_nan=True):
                return False
        elif not (x.where(x.notna(), "").astype(str)
                  == y.where(y.notna(), "").astype(str)).all():
            return False
    return True


# ----------------------------------------------------------------------------- 1. open ground
def open_ground_speed(rounds: int, options: int, seed: int) -> dict:
    """Chained random options, before and after interleaved round by round."""
    bodies = {}
    for name in SETTINGS:
        with settings(name):
            bodies[name] = Body.variant(VARIANT)
    rng = np.random.default_rng(seed)
    times = {n: [] for n in SETTINGS}  # per round: wall, CPU, simulated seconds
    identical = True
    for r in range(rounds):
        gaits = measure.random_sequence(rng, options)
        heading = float(rng.uniform(-np.pi, np.pi))
        ends, records = {}, {}
        for name in order(r):
            body = bodies[name]
            with settings(name):
                start = body.sim_time
                wall, cpu = time.perf_counter(), time.process_time()
                records[name] = measure.chained_options(body, gaits, heading)
                times[name].append((time.perf_counter() - wall, time.process_time() - cpu,
                                    body.sim_time - start))
            ends[name] = sim.get_state(body.model, body.data)
        identical &= (bool(np.array_equal(ends["before"], ends["after"]))
                      and records["before"] == records["after"])
    return {"models": {n: describe(b.model) for n, b in bodies.items()}, "times": times,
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
        for name in order(r):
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
            poses[name] = sim.get_state(env.body.model, env.body.data)
        poses_equal &= bool(np.array_equal(poses["before"], poses["after"]))
        done += n
        r += 1
    for name in SETTINGS:
        close_run(name)
    return {"models": {n: describe(e.body.model) for n, e in envs.items()},
            "stats": stats, "times": times, "identical": poses_equal}


# ----------------------------------------------------------------------------- 3. gait stats
def gait_statistics(chains: int, options: int, seed: int) -> dict:
    """The open-ground measurement's calibrated chains, before and after interleaved by chain.

    Returns per setting the rows of every chain (``OpenGround.run``'s, in chain order).
    """
    task = dataclasses.replace(OPEN_GROUND_TASK, chains=chains, options=options, seed=seed)
    rows = {n: [] for n in SETTINGS}
    for chain in range(chains):
        for name in order(chain):
            with settings(name):
                frame, _ = task.run(VARIANT_INDEX * chains + chain)
            rows[name].append(frame)
    return rows


def records_of(frame: pd.DataFrame) -> list[measure.OptionRecord]:
    """The option records in an open-ground measurement's rows."""
    return [measure.OptionRecord(r.gait, r.along, r.across, r.turn, bool(r.fell))
            for r in frame.itertuples()]


# ----------------------------------------------------------------------------- 4. stand-ups
def stand_up_trials(seed: int, trials: int, pushes: int) -> dict:
    """Dropped stand-ups (before and after interleaved trial by trial, timed) and pushed ones.

    Each dropped group draws its poses as the stand-ups measurement's group does (from the seed
    sequence (seed, 2, variant, group)); its rows have the measurement's columns. The pushes
    are the measurement's push group with ``pushes`` falls.
    """
    bodies = {}
    for name in SETTINGS:
        with settings(name):
            bodies[name] = Body.variant(VARIANT, standup_motions="adapted")
    groups = {}  # group index -> setting -> rows
    times = {n: [0.0, 0.0, 0.0] for n in SETTINGS}  # wall, CPU, simulated seconds of get_up
    for g, side, _ in DROP_GROUPS:
        groups[g] = {n: [] for n in SETTINGS}
        rngs = {n: np.random.default_rng([seed, 2, VARIANT_INDEX, g]) for n in SETTINGS}
        for trial in range(trials):
            for name in order(trial):
                body = bodies[name]
                with settings(name):
                    standup.drop_lying(body.model, body.data, rngs[name], side, body.stance_deg)
                    wall, cpu = time.perf_counter(), time.process_time()
                    result = body.get_up()
                    times[name][0] += time.perf_counter() - wall
                    times[name][1] += time.process_time() - cpu
                times[name][2] += result.seconds
                groups[g][name].append({
                    "variant": VARIANT, "motions": "adapted", "start": f"dropped on {side}",
                    "trial": trial, "gait": "", "side": result.side, "turns": result.turns,
                    "success": result.success, "sim_seconds": result.seconds})
    g, _ = PUSH_GROUP
    task = dataclasses.replace(
        STANDUPS_TASK, seed=seed,
        groups=tuple((m, s, pushes) if i == g else (m, s, c)
                     for i, (m, s, c) in enumerate(STANDUPS_TASK.groups)))
    groups[g] = {}
    for name in SETTINGS:
        with settings(name):
            frame, _ = task.run(VARIANT_INDEX * len(task.groups) + g)
        groups[g][name] = frame.to_dict("records")
    return {"groups": {g: {n: pd.DataFrame(rows) for n, rows in by.items()}
                       for g, by in groups.items()}, "times": times}


# ----------------------------------------------------------------------------- printing
def speed_line(label: str, simulated: float, times: list[tuple]) -> tuple[float, float]:
    wall = sum(t[0] for t in times)
    cpu = sum(t[1] for t in times)
    print(f"  {label:<7} {simulated:8.0f} sim s  wall {wall:7.2f} s -> {simulated / wall:6.1f}x"
          f"   CPU {cpu:7.2f} s -> {simulated / cpu:6.1f}x")
    return simulated / wall, simulated / cpu


def print_speeds(title: str, times: dict) -> None:
    """Speeds of both settings from their (wall, CPU, simulated) seconds per round."""
    print(f"\n{title}")
    result = {n: speed_line(n, sum(t[2] for t in times[n]), times[n]) for n in SETTINGS}
    paired = [(b[1] / b[2]) / (a[1] / a[2])
              for b, a in zip(times["before"], times["after"], strict=True)]
    print(f"  after / before: wall {result['after'][0] / result['before'][0]:.3f}x, "
          f"CPU {result['after'][1] / result['before'][1]:.3f}x; median of the rounds' CPU "
          f"ratios {np.median(paired):.3f}x (quartiles {np.quantile(paired, 0.25):.3f}–"
          f"{np.quantile(paired, 0.75):.3f}, {len(paired)} rounds)")


def print_gait_table(rows: dict, seed: int, options: int) -> None:
    frames = {n: pd.concat(rows[n], ignore_index=True) for n in SETTINGS}
    summaries = {n: measure.summarise(records_of(frames[n])) for n in SETTINGS}
    chains = len(rows["after"])
    print(f"\nGait statistics on open ground ({OPEN_GROUND}'s {VARIANT} chains, {chains} of "
          f"{options} options; options that fell excluded from along/across/turn)")
    print(f"  {'gait':<9}{'setting':<8}{'n':>5}{'along mean':>12}{'sd':>8}{'across mean':>13}"
          f"{'sd':>8}{'|turn| deg':>12}{'falls':>8}")
    for g in measure.GAIT_DIRECTIONS:
        for n in SETTINGS:
            s = summaries[n]
            print(f"  {g:<9}{n:<8}{s[f'{g}_n']:>5}{s[f'{g}_along_mean']:>12.4f}"
                  f"{s[f'{g}_along_sd']:>8.4f}{s[f'{g}_across_mean']:>13.4f}"
                  f"{s[f'{g}_across_sd']:>8.4f}{s[f'{g}_abs_turn_mean']:>12.2f}"
                  f"{s[f'{g}_fall_rate']:>8.3f}")
        b, a = summaries["before"], summaries["after"]
        rate, count = b[f"{g}_fall_rate"], b[f"{g}_n"]
        binomial = np.sqrt(max(rate, 1.0 / count) * (1 - rate) / count) if count else np.nan
        print(f"  {'':<9}{'diff':<8}{'':>5}"
              f"{(a[f'{g}_along_mean'] - b[f'{g}_along_mean']) / b[f'{g}_along_sd']:>11.2f}σ"
              f"{'':>8}"
              f"{(a[f'{g}_across_mean'] - b[f'{g}_across_mean']) / b[f'{g}_across_sd']:>12.2f}σ"
              f"{'':>8}{a[f'{g}_abs_turn_mean'] - b[f'{g}_abs_turn_mean']:>+12.2f}"
              f"{a[f'{g}_fall_rate'] - b[f'{g}_fall_rate']:>+8.3f} (binomial sd {binomial:.3f})")
    for n in SETTINGS:
        f = frames[n]
        print(f"  {n:<7} recoveries after {int(f['fell'].sum())} falls: "
              f"{int(f['attempts'].sum())} stand-up attempts, {int(f['standups'].sum())} "
              f"successful, {int(f['assisted'].sum())} assisted")
    same = frames["before"].equals(frames["after"])
    print(f"  the option rows before and after are {'identical' if same else 'different'}")
    cached, why = cached_rows(OPEN_GROUND, OPEN_GROUND_TASK, seed, options)
    if cached is None:
        print(f"  not compared with the cached {OPEN_GROUND}: {why}")
        return
    compared = min(chains, OPEN_GROUND_TASK.chains)
    mine = cached[cached["variant"] == VARIANT]
    for n in SETTINGS:
        match = all(same_rows(rows[n][c], mine[mine["chain"] == c].sort_values("option"))
                    for c in range(compared))
        print(f"  {n}: its first {compared} chains {'match' if match else 'do not match'} the "
              f"cached {OPEN_GROUND} rows (of {OPEN_GROUND_TASK.chains} chains)")


def print_standups(result: dict, seed: int) -> None:
    groups, times = result["groups"], result["times"]
    print(f"\nStand-ups (one attempt each, drawn as {STANDUPS}'s {VARIANT} groups: dropped on "
          f"the back, front or a side; pushed while walking)")
    for g, by in groups.items():
        start = STANDUPS_TASK.groups[g][1]
        start = "pushed while walking" if start == "push" else f"dropped on {start}"
        parts = [f"{n} {int(by[n]['success'].sum()) if len(by[n]) else 0}/{len(by[n])}"
                 for n in SETTINGS]
        print(f"  {start:<22} " + ", ".join(parts))
    same = all(by["before"].equals(by["after"]) for by in groups.values())
    print(f"  the stand-up rows before and after are {'identical' if same else 'different'}")
    for n in SETTINGS:
        wall, cpu, simulated = times[n]
        print(f"  {n:<7} dropped stand-ups (get_up only): {simulated:6.0f} sim s, wall "
              f"{simulated / wall:6.1f}x, CPU {simulated / cpu:6.1f}x")
    cached, why = cached_rows(STANDUPS, STANDUPS_TASK, seed)
    if cached is None:
        print(f"  not compared with the cached {STANDUPS}: {why}")
        return
    for n in SETTINGS:
        match = True
        for g, by in groups.items():
            unit = cached[cached["seed"] == VARIANT_INDEX * len(STANDUPS_TASK.groups) + g]
            k = min(len(unit), len(by[n]))
            match &= same_rows(by[n].iloc[:k], unit.iloc[:k])
        print(f"  {n}: its rows {'match' if match else 'do not match'} the cached {STANDUPS} "
              f"rows of the same groups (their first attempts, as many as both have)")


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
    ap.add_argument("--chains", type=int, default=OPEN_GROUND_TASK.chains,
                    help="gait-statistics chains (default: the open-ground measurement's, "
                         "%(default)s)")
    ap.add_argument("--options", type=int, default=OPEN_GROUND_TASK.options,
                    help="options per gait-statistics chain (default: the measurement's, "
                         "%(default)s)")
    ap.add_argument("--standup-trials", type=int, default=DROP_GROUPS[0][2],
                    help="dropped stand-up trials per side (default: the stand-ups "
                         "measurement's, %(default)s)")
    ap.add_argument("--pushes", type=int, default=PUSH_GROUP[1],
                    help="pushed falls to stand up from (default: the measurement's, "
                         "%(default)s)")
    ap.add_argument("--seed", type=int, default=report.REPORT_SEED,
                    help="seed of everything (default: the measurements', %(default)s)")
    ap.add_argument("--quick", action="store_true", help="a short run (fewer of everything)")
    args = ap.parse_args(argv)
    if args.quick:
        args.rounds, args.round_options, args.field_options = 4, 10, 60
        args.chains, args.standup_trials, args.pushes = 2, 4, 6
    print(f"bench_field3d: {platform.node()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f}, mujoco {mujoco.__version__}, python "
          f"{platform.python_version()}")

    ground = open_ground_speed(args.rounds, args.round_options, args.seed)
    for n in SETTINGS:
        print(f"  {n} model (open ground): {ground['models'][n]}")
    print_speeds(f"(a) Open ground, {args.rounds} rounds of {args.round_options} chained random "
                 f"options per setting (states and records after each round "
                 f"{'identical' if ground['identical'] else 'different'} before/after)",
                 ground["times"])

    field = field_speed(args.field_options, args.chunk, args.seed)
    for n in SETTINGS:
        print(f"  {n} model (field): {field['models'][n]}")
    print_speeds(f"(b) Field task, {args.field_options} random actions per setting in chunks of "
                 f"{args.chunk} (states after each chunk "
                 f"{'identical' if field['identical'] else 'different'} before/after)",
                 field["times"])
    for n in SETTINGS:
        s = field["stats"][n]
        print(f"  {n:<7} runs {s['episodes']}, falls {s['falls']} ({s['falls'] / s['options']:.3f}"
              f" per option), stand-up attempts {s['attempts']}, successful {s['standups']}, "
              f"assisted {s['assisted']}, sim s {s['sim_seconds']:.1f}")

    print_gait_table(gait_statistics(args.chains, args.options, args.seed), args.seed,
                     args.options)
    print_standups(stand_up_trials(args.seed, args.standup_trials, args.pushes), args.seed)


if __name__ == "__main__":
    main()
