"""``swirl run`` (simulate one system, print its observables) and ``swirl config`` (an engine's settings). CGS
units.

Both read the same options: one ``--field-name`` per Scene field (:func:`add_scene_options`, defaults the paper's)
and the engine's ``--dt`` and ``--set KEY=VALUE`` (:func:`add_engine_options`). ``swirl run`` checks everything
it can before its first step (:func:`check_run`: placement, the engine's guard, run length, frames in memory,
the output file), each error one line naming the option. ``--json`` prints the keys :data:`RUN_JSON_KEYS`; a
run on a floor also prints its floor contact (:data:`FLOOR_KEYS`), which ``--json`` carries always (null off the
floor, so the key set is the same for every run).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from reference_dem import Scene, StabilityError
from reference_dem import floor_contact as floor
from reference_dem.observables import SUMMARY_KEYS
from reference_dem.scene import SCENE_FIELDS

from .options import (
    DT,
    PERIODS,
    SCENE_RANGES,
    SETTLE,
    cli_spelling,
    engine_config,
    help_text,
    integer,
    warn_unused,
)
from .signals import checkpoint

#: The floor-contact keys of a run on a floor (``reference_dem.floor_contact.KEYS``, the floor study's
#: FLOOR_COLUMNS, computed by the same ``floor_contact``): airborne_fraction [-], max_hop, max_floor_penetration,
#: mean_floor_penetration [cm] over the measured frames; null in ``--json`` for a run without a floor.
FLOOR_KEYS = floor.KEYS
#: Keys of ``swirl run --json`` (a contract with scripts: extend, never rename): the run's identity, every
#: observable of ``reference_dem.observables.SUMMARY_KEYS``, the floor contact (:data:`FLOOR_KEYS`, null off the
#: floor), then how it ran.
RUN_JSON_KEYS = (
    "engine", "contact_model", "n", "seed", *SUMMARY_KEYS, *FLOOR_KEYS, "wall_s", "steps", "dt", "periods",
    "settle", "start", "engine_code", "settings",
)  # fmt: skip
#: How ``swirl run`` prints an estimate (a summary key with an ``_err`` partner): label and unit. An
#: estimate not listed here prints under its key.
RUN_LABELS = {
    "f": ("f (paper eq. measure)", "rad/s"),
    "omega_l": ("Omega_L (moment-weighted)", "rad/s"),
    "omega_wall": ("wall-layer angular velocity", "rad/s"),
    "D": ("D (paper eq. diffusion)", "cm^2/s"),
    "phase_lag": ("phase lag behind inertial force", "rad"),
}
#: How ``swirl run`` prints the floor contact of a run on a floor: label and unit (``floor_contact.UNITS``).
FLOOR_LABELS = {
    "airborne_fraction": ("airborne (sphere-frames off floor)", "fraction"),
    "max_hop": ("highest hop above touching", "cm"),
    "max_floor_penetration": ("deepest floor penetration", "cm"),
    "mean_floor_penetration": ("mean floor penetration", "cm"),
}


def add_scene_options(parser: argparse.ArgumentParser, with_n: bool = True) -> None:
    """One ``--field-name`` option per Scene field (defaults: the paper's)."""
    group = parser.add_argument_group("scene (CGS units; defaults are the paper's)")
    defaults = Scene()
    for name in SCENE_FIELDS:
        if name == "n" and not with_n:
            continue
        flag = "--" + name.replace("_", "-")
        kind = SCENE_RANGES[name]
        group.add_argument(flag, dest=name, type=kind, default=None, metavar=kind.kind.__name__.upper(),
                           help=f"default {getattr(defaults, name)}; {kind.describe()}")


def scene_from_args(args: argparse.Namespace, **fixed: Any) -> Scene:
    """The Scene of the ``--field`` options; its errors name the options (``--mu-wall``, not ``Scene.mu_wall``)."""
    values = {name: getattr(args, name, None) for name in SCENE_FIELDS}
    values.update(fixed)
    try:
        return Scene(**{k: v for k, v in values.items() if v is not None})
    except (TypeError, ValueError) as exc:
        raise ValueError(re.sub(r"Scene\.(\w+)", lambda m: "--" + m.group(1).replace("_", "-"), str(exc))) from None


def add_engine_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("engine")
    group.add_argument("--dt", type=DT, default=None,
                       help=f"time step [s], {DT.describe()} (default: the engine config's)")
    group.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="engine config setting, repeatable (e.g. --set integrator=gear5, --set iterations=20); "
        "`swirl config --engine E` lists them",
    )


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: Most integration steps one ``swirl run`` may take (settle + periods) / dt: 10^10 steps are days of CPU;
#: more is a typo in --dt or --periods, not a run.
MAX_STEPS = 1e10
#: Trajectory formats of ``swirl run --out``, by suffix.
OUT_SUFFIXES = (".npz", ".gsd")


def check_out_file(text: str) -> Path:
    """``swirl run --out``: a file name ending in .npz or .gsd in an existing, writable folder (checked before
    the run, so a long run never fails at its end)."""
    path = Path(text)
    if text.endswith(("/", "\\")) or path.is_dir():
        raise ValueError(f"--out {text}: is a folder; give a file name such as {path / 'run.npz'}")
    if path.suffix not in OUT_SUFFIXES:
        raise ValueError(f"--out {text}: the file name must end in .npz (swirl's format) or .gsd (OVITO, freud, "
                         f"HOOMD-blue), got {path.suffix or 'no suffix'!r}")
    folder = path.parent
    if not folder.is_dir():
        raise ValueError(f"--out {text}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise ValueError(f"--out {text}: folder {str(folder)!r} is not writable")
    # os.access says yes to root everywhere (and to read-only mounts, /proc): create and remove a file there,
    # so a run never ends in a raw "[Errno 2] No such file or directory: 'x.npz.tmp'" after its simulation.
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=f".{path.name}.", suffix=".probe"):
            pass
    except OSError as exc:
        raise ValueError(f"--out {text}: cannot write in folder {str(folder)!r} ({exc.strerror or exc})") from None
    return path


def check_run(args: argparse.Namespace, scene: Scene, config: Any) -> Any:
    """Everything ``swirl run`` can check before its first step; ValueErrors name the options. Returns the run's
    :class:`reference_dem.schedule.Schedule`."""
    from reference_dem.accumulate import check_frames_fit
    from reference_dem.placement import check_fits
    from reference_dem.schedule import make_schedule
    from studies.engines import DEFAULT_FIELDS

    try:
        check_fits(scene, seed=args.seed if args.start == "crystal" else None)  # the run reuses this placement
    except ValueError as exc:
        raise ValueError(str(exc).replace("Scene.n=", "--n ", 1)) from None
    try:
        config.validate(scene)
    except StabilityError as exc:
        raise StabilityError(cli_spelling(str(exc))) from None
    steps = (args.periods + args.settle) * scene.period / config.dt
    if steps > MAX_STEPS:
        raise ValueError(f"--periods {args.periods:g} and --settle {args.settle:g} at dt = {config.dt:g} s are "
                         f"{steps:.3g} steps (more than {MAX_STEPS:.0e}); use a larger --dt or a shorter run")
    try:
        sched = make_schedule(scene.period, config.dt, args.periods, args.settle, args.sample_every)
    except ValueError as exc:
        msg = re.sub(r"\bperiods=", "--periods ", str(exc))
        msg = msg.replace("sample_every=", "--sample-every ").replace("increase periods", "increase --periods")
        raise ValueError(msg.replace("decrease sample_every", "decrease --sample-every")) from None
    if args.out is not None:
        check_out_file(args.out)
    if keeps_frames(args):
        try:
            check_frames_fit(sched.n_frames, scene.n, DEFAULT_FIELDS, option="--periods")
        except ValueError as exc:
            msg = str(exc).replace("(keep_frames)", "(leave out --out)")
            raise ValueError(msg.replace("larger sample_every", "larger --sample-every")) from None
    if args.periods < 2:
        print(f"note: --periods {args.periods:g} < 2: the +- errors will be nan, because each block average spans at "
              "least one drive period and an error needs >= 2 blocks", file=sys.stderr)
    return sched


def keeps_frames(args: argparse.Namespace) -> bool:
    """Whether ``swirl run`` keeps every frame: to write them (``--out``), or where the engine cannot
    accumulate the observables while it runs; otherwise memory does not grow with ``--periods``."""
    from studies import engines

    return args.out is not None or not engines.get(args.engine).streams


def _checkpoint(fraction: float) -> None:
    """The progress callback without ``--progress``: a Ctrl-C a library swallowed (numba compiling) stops the run
    here rather than at its end (``Progress.update`` does the same with ``--progress``)."""
    checkpoint()


def cmd_run(args: argparse.Namespace) -> int:
    from reference_dem import observables
    from studies import engines
    from studies.progress import Progress

    scene = scene_from_args(args)
    engine = engines.get(args.engine)
    config = engine_config(engine, args.settings, args.dt)
    sched = check_run(args, scene, config)
    warn_unused(engine, config, [f for f in SCENE_FIELDS if getattr(args, f, None) is not None],
                lambda name: "--" + name.replace("_", "-"))
    unstable = engine.unstable_dt_warning(scene, config, "--dt")
    if unstable:
        warnings.warn(unstable, stacklevel=1)
    # Labels follow the law that ran: a --set that selects another entry's contact law (--engine dem --set
    # tangential=spring) runs, and is labelled as, that entry's model.
    model = engine.model_name(config)
    if model != engine.name and model in engines.ENGINES:
        print(f"note: --engine {engine.name} with these --set values runs the {model} model "
              f"({engines.get(model).describe_contact(config)}); the run is labelled {model}", file=sys.stderr)
    labels = engines.get(model) if model in engines.ENGINES else engine
    from reference_dem.starts import initial_for
    from studies.budget import PROCESS_BYTES, check_budget, run_bytes

    what = f"swirl run ({model}, N = {scene.n})"
    cpu = engine.cost(scene, config, args.periods, args.settle)
    memory = PROCESS_BYTES + run_bytes(scene.n, scene.period, config.dt, args.periods, args.settle,
                                       args.sample_every, None if keeps_frames(args) else 0.0)
    lower = "shorter --periods or --settle, a larger --sample-every, or a smaller --n"
    if args.estimate:  # the start's checks too (a --state file read, a disk dropped in), then the plan, no run
        initial_for(args.start, scene, args.seed, args.state, model)
        print(f"{what}: 1 run to do (--estimate: nothing is run or written): {sched.total_steps} steps of dt = "
              f"{config.dt:g} s ({args.settle:g} settling + {args.periods:g} measured periods), {sched.n_frames} "
              "frames sampled, " + ("all kept" if keeps_frames(args) else "accumulated as it runs (the last kept)")
              + (f", to be written to {args.out}" if args.out else ""), file=sys.stderr)
        check_budget(what, cpu, cpu, memory, 1, args.yes, lower, estimate=True)
        return 0
    check_budget(what, cpu, cpu, memory, 1, args.yes, lower)

    initial = initial_for(args.start, scene, args.seed, args.state, model)
    bar = Progress(1.0, f"{model} N={scene.n}") if args.progress else None
    t0 = time.perf_counter()
    try:
        traj = engine.simulate_one(scene, config, periods=args.periods, settle=args.settle, seed=args.seed,
                                   sample_every=args.sample_every, progress=_checkpoint if bar is None else bar.update,
                                   initial=initial, **({} if keeps_frames(args) else {"keep_frames": 1}))
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    summary = observables.run_summary(traj)
    # The floor study's own coding of the floor contact (studies.sweep_task._row): NaN each off the floor.
    on_floor = floor.recorded(traj)
    contact_keys = floor.floor_contact(traj)
    from studies.sweep_task import described_contact

    contact = described_contact(labels, config, scene)  # the law as run (a non-default k_t is named, not "default")
    values = {
        "engine": traj.engine, "engine_code": traj.engine_code, "contact_model": contact, "n": scene.n,
        "seed": args.seed, **summary, **contact_keys,
        "wall_s": traj.info.get("wall_s", wall), "steps": traj.info.get("steps"),
        "dt": traj.info.get("dt", getattr(config, "dt", None)), "periods": args.periods, "settle": args.settle,
        "start": args.start, "settings": changed_settings(engine, config),
    }  # fmt: skip
    result = {k: values[k] for k in RUN_JSON_KEYS}
    if args.out:
        if Path(args.out).suffix == ".gsd":
            from reference_dem.gsd_export import write_gsd

            result["out"] = str(write_gsd(traj, args.out))
        else:
            result["out"] = str(traj.save(args.out))
    if args.json:
        print(json.dumps({k: _finite_or_none(v) for k, v in result.items()}, sort_keys=False))
        return 0
    print(f"engine {traj.engine} ({contact})  N = {scene.n}  seed {args.seed}  dt = {result['dt']} s  "
          f"steps {result['steps']}")
    if values["settings"]:
        print("  settings as run (not the defaults): "
              + ", ".join(f"{k}={v}" for k, v in values["settings"].items()))
    print(f"  measured {args.periods} periods after {args.settle} settling periods ({summary['measured_s']:.3g} s)")
    for key in SUMMARY_KEYS:
        if key + "_err" in SUMMARY_KEYS:
            label, unit = RUN_LABELS.get(key, (key, ""))
            print(f"  {label:34s} {summary[key]: .5g} +- {summary[key + '_err']:.2g} {unit}")
    if on_floor:
        for key in FLOOR_KEYS:
            label, unit = FLOOR_LABELS[key]
            print(f"  {label:34s} {contact_keys[key]: .5g} {unit}")
    print(f"  wall time {result['wall_s']:.3g} s")
    if "out" in result:
        print(f"  trajectory written to {result['out']}")
    return 0


def changed_settings(engine: Any, config: Any) -> dict[str, Any]:
    """The config fields that differ from the engine's default, as run (e.g. pymunk's ``frame``), {} for none."""
    return engine.changed_settings(config)


def cmd_config(args: argparse.Namespace) -> int:
    from studies import engines

    engine = engines.get(args.engine)
    cfg = engine_config(engine, args.settings, args.dt)
    changed = bool(args.settings) or args.dt is not None
    scene = scene_from_args(args)  # scene options are checked even when only listing
    forced: list[str] = []
    if changed:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                cfg.validate(scene)
            except StabilityError as exc:
                raise StabilityError(cli_spelling(str(exc))) from None
        # Nothing runs here: a guard that force=true overrides is said as what a run would do.
        forced = [re.sub(r"( or force=True)?; running anyway \(force=True\)$", "", str(w.message)) for w in caught]
        for text in forced:
            print(f"swirl: warning: {cli_spelling(text)}; --set force=true: a run goes on past this guard",
                  file=sys.stderr)
    if not changed:
        what = "and defaults"
    elif forced:
        what = "with your changes (past the engine's guard for the scene, run only because force=true)"
    else:
        what = "with your changes (valid for the scene)"
    print(f"{type(cfg).__name__} settings {what}; change them with swirl run ... --set KEY=VALUE:")
    for f in dataclasses.fields(cfg):
        print(f"  {f.name} = {getattr(cfg, f.name)!r}")
    doc = type(cfg).__doc__
    if doc and args.doc:
        print()
        print(help_text(doc.strip()))
    elif doc:
        print(f"(what each setting means, units and evidence: swirl config --engine {engine.name} --doc)")
    return 0


def register(sub: argparse._SubParsersAction, groups: dict[str, argparse._SubParsersAction]) -> None:
    """Add ``swirl run`` and ``swirl config`` to ``sub`` (``groups``, the study/plot/bench sub-parsers, unused)."""
    from studies import engines

    run = sub.add_parser(
        "run",
        help="simulate one system and print f, Omega_L, the wall-layer angular velocity, D",
        description="Simulate one swirled dish and print its observables (angular velocities in rad/s, "
        "positive counterclockwise; D in cm^2/s). --json prints one JSON object with the keys "
        + ", ".join(RUN_JSON_KEYS)
        + " (and more); a run on a floor (--set floor=true) also prints its floor contact over the measured "
        "frames: airborne_fraction (fraction of sphere-frames off the floor), max_hop, max_floor_penetration, "
        "mean_floor_penetration (cm), null in --json for a run without a floor (the key set is fixed).",
    )
    run.add_argument("--engine", choices=engines.names(), default=engines.names()[0],
                     help=f"engine (default {engines.names()[0]})")
    run.add_argument("--periods", type=PERIODS, default=20.0,
                     help=f"measured drive periods, {PERIODS.describe()} (default 20; < 2 gives nan error bars)")
    run.add_argument("--settle", type=SETTLE, default=10.0,
                     help=f"unrecorded settling periods first, {SETTLE.describe()} (default 10)")
    run.add_argument("--seed", type=integer(0, 2**63 - 1), default=0,
                     help="seed of the initial placement, an integer >= 0 (default 0)")
    run.add_argument("--sample-every", type=integer(1, 10**9), default=None,
                     help="steps between frames, an integer >= 1 (default ~50 frames a period)")
    run.add_argument("--out", default=None, metavar="FILE",
                     help="write the trajectory to FILE: .npz (swirl's format, Trajectory.load) or .gsd (for "
                     "OVITO, freud, HOOMD-blue); its folder must exist")
    alone = run.add_mutually_exclusive_group()
    alone.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    alone.add_argument("--estimate", action="store_true",
                       help="only print the plan (steps, frames) and the estimated time and memory, after checking "
                       "every option as a run would, then exit: nothing is run or written (no --out file)")
    from reference_dem.starts import STARTS

    run.add_argument("--start", choices=STARTS, default="crystal",
                     help="start protocol (reference_dem/starts.py; default crystal, today's placement): "
                     "crystal, compress (random, radii grown), pour (N-1 state + a disk dropped in), remove "
                     "(N+1 state - a random disk)")
    run.add_argument("--state", default=None, metavar="FILE",
                     help="--start pour/remove: the trajectory (.npz or .gsd, swirl run --out) of N-1 / N+1 disks to "
                     "continue")
    run.add_argument("--progress", action="store_true", help="show a progress bar on stderr")
    run.add_argument("--yes", action="store_true",
                     help="start without asking even when the estimate (printed first) is above 15 min or 4 GB; "
                     "without a terminal a run that large is refused unless --yes is given")
    add_scene_options(run)
    add_engine_options(run)
    run.set_defaults(func=cmd_run)

    cfg = sub.add_parser("config", help="list an engine's settings and defaults (with --set: check a change)",
                         description="List an engine's config settings and their defaults. With --set KEY=VALUE "
                         "(and --dt) show the config with those changes, checked against the paper's scene (or "
                         "the scene options given); the same --set works in swirl run and, as --set-ENGINE, in "
                         "the studies.")
    cfg.add_argument("--engine", choices=engines.names(), default=engines.names()[0],
                     help=f"engine (default {engines.names()[0]})")
    cfg.add_argument("--doc", action="store_true", help="also print what each setting means (units, defaults, "
                     "the evidence behind them)")
    add_scene_options(cfg)
    add_engine_options(cfg)
    cfg.set_defaults(func=cmd_config)
