"""The ``swirl`` command: run one system, run studies, draw plots, benchmark, stress-test. CGS units.

Each subcommand's ``--help`` explains its options. Studies, plots, benchmarks and stress tests live in
their own modules in ``studies/`` and register themselves here through ``register(subparsers, groups)``,
where ``groups`` maps "study", "plot" and "bench" to the sub-parsers of ``swirl study|plot|bench``.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

from reference_dem import Scene, SimulationError, StabilityError
from reference_dem.observables import SUMMARY_KEYS
from reference_dem.scene import SCENE_FIELDS

#: Modules that add subcommands, each with ``register(subparsers, groups)``. A missing or mistyped name
#: fails ``swirl`` at once (ModuleNotFoundError naming it): edit this one constant to add or move a study.
SUBCOMMAND_MODULES = ("studies.reversal", "studies.plots", "studies.ablation", "studies.phase", "studies.bench",
                      "studies.stress")

#: Keys of ``swirl run --json`` (a contract with scripts: extend, never rename): the run's identity, every
#: observable of ``reference_dem.observables.SUMMARY_KEYS``, then how it ran.
RUN_JSON_KEYS = (
    "engine", "contact_model", "n", "seed", *SUMMARY_KEYS, "wall_s", "steps", "dt", "periods", "settle",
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


def add_command(group: argparse._SubParsersAction, name: str, doc: str | None, help_: str,
                func: Callable[[argparse.Namespace], int], epilog: str = "") -> argparse.ArgumentParser:
    """Add subcommand ``name`` to ``group`` (e.g. the sub-parsers of ``swirl study``): one line of ``help_``
    in the group's list, the module docstring ``doc`` (+ ``epilog``) as its ``--help``, run by ``func``."""
    p = group.add_parser(name, help=help_, description=(doc or help_) + epilog,
                         formatter_class=argparse.RawDescriptionHelpFormatter)
    p.set_defaults(func=func)
    return p


def add_plot_command(group: argparse._SubParsersAction, name: str, doc: str | None, help_: str,
                     draw: Callable[..., list], folder_help: str) -> argparse.ArgumentParser:
    """A ``swirl plot NAME FOLDER`` command: ``draw(Path(folder))`` returns the files written, printed."""

    def cmd(args: argparse.Namespace) -> int:
        from pathlib import Path

        for path in draw(Path(args.folder)):
            print(path)
        return 0

    p = add_command(group, name, doc, help_, cmd)
    p.add_argument("folder", help=folder_help)
    return p


def add_scene_options(parser: argparse.ArgumentParser, with_n: bool = True) -> None:
    """One ``--field-name`` option per Scene field (defaults: the paper's)."""
    group = parser.add_argument_group("scene (CGS units; defaults are the paper's)")
    defaults = Scene()
    for name in SCENE_FIELDS:
        if name == "n" and not with_n:
            continue
        kind = int if name in ("n", "sense") else float
        flag = "--" + name.replace("_", "-")
        group.add_argument(flag, dest=name, type=kind, default=None, help=f"default {getattr(defaults, name)}")


def scene_from_args(args: argparse.Namespace, **fixed: Any) -> Scene:
    values = {name: getattr(args, name, None) for name in SCENE_FIELDS}
    values.update(fixed)
    return Scene(**{k: v for k, v in values.items() if v is not None})


def add_engine_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("engine")
    group.add_argument("--dt", type=float, default=None, help="time step [s] (default: the engine config's)")
    group.add_argument(
        "--set",
        dest="settings",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="engine config setting, repeatable (e.g. --set integrator=gear5, --set iterations=20); "
        "`swirl config --engine E` lists them",
    )


def parse_settings(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def cmd_run(args: argparse.Namespace) -> int:
    from reference_dem import observables
    from studies import engines
    from studies.progress import Progress

    scene = scene_from_args(args)
    engine = engines.get(args.engine)
    config = engine.make_config(parse_settings(args.settings), dt=args.dt)
    bar = Progress(1.0, f"{args.engine} N={scene.n}") if args.progress else None
    t0 = time.perf_counter()
    traj = engine.simulate_one(scene, config, periods=args.periods, settle=args.settle, seed=args.seed,
                               sample_every=args.sample_every, progress=None if bar is None else bar.update)
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - t0
    summary = observables.summary(traj)
    values = {
        "engine": args.engine, "contact_model": engine.contact_model, "n": scene.n, "seed": args.seed, **summary,
        "wall_s": traj.info.get("wall_s", wall), "steps": traj.info.get("steps"),
        "dt": traj.info.get("dt", getattr(config, "dt", None)), "periods": args.periods, "settle": args.settle,
    }  # fmt: skip
    result = {k: values[k] for k in RUN_JSON_KEYS}
    if args.out:
        result["out"] = str(traj.save(args.out))
    if args.json:
        print(json.dumps({k: _finite_or_none(v) for k, v in result.items()}, sort_keys=False))
        return 0
    print(f"engine {args.engine} ({engine.contact_model})  N = {scene.n}  seed {args.seed}  dt = {result['dt']} s  "
          f"steps {result['steps']}")
    print(f"  measured {args.periods} periods after {args.settle} settling periods ({summary['measured_s']:.3g} s)")
    for key in SUMMARY_KEYS:
        if key + "_err" in SUMMARY_KEYS:
            label, unit = RUN_LABELS.get(key, (key, ""))
            print(f"  {label:34s} {summary[key]: .5g} +- {summary[key + '_err']:.2g} {unit}")
    print(f"  wall time {result['wall_s']:.3g} s")
    if "out" in result:
        print(f"  trajectory written to {result['out']}")
    return 0


def cmd_config(args: argparse.Namespace) -> int:
    from studies import engines

    cfg = engines.get(args.engine).default_config()
    print(f"{type(cfg).__name__} settings (swirl ... --set KEY=VALUE):")
    for f in dataclasses.fields(cfg):
        print(f"  {f.name} = {getattr(cfg, f.name)!r}")
    doc = type(cfg).__doc__
    if doc:
        print()
        print(doc.strip())
    return 0


def build_parser() -> argparse.ArgumentParser:
    from studies import engines

    parser = argparse.ArgumentParser(
        prog="swirl",
        description="Swirling granular matter (Scherer et al., PRE 54, R4560, 1996) in several engines: "
        + "; ".join(f"'{e.name}', {e.label}" for e in engines.ENGINES.values()) + ". CGS units.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    run = sub.add_parser(
        "run",
        help="simulate one system and print f, Omega_L, the wall-layer angular velocity, D",
        description="Simulate one swirled dish and print its observables (angular velocities in rad/s, "
        "positive counterclockwise; D in cm^2/s). --json prints one JSON object with the keys "
        + ", ".join(RUN_JSON_KEYS)
        + " (and more).",
    )
    run.add_argument("--engine", choices=engines.names(), default=engines.names()[0],
                     help=f"engine (default {engines.names()[0]})")
    run.add_argument("--periods", type=float, default=20.0, help="measured drive periods (default 20)")
    run.add_argument("--settle", type=float, default=10.0, help="unrecorded settling periods first (default 10)")
    run.add_argument("--seed", type=int, default=0, help="seed of the initial placement (default 0)")
    run.add_argument("--sample-every", type=int, default=None, help="steps between frames (default ~50/period)")
    run.add_argument("--out", default=None, help="write the trajectory to this .npz file")
    run.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    run.add_argument("--progress", action="store_true", help="show a progress bar on stderr")
    add_scene_options(run)
    add_engine_options(run)
    run.set_defaults(func=cmd_run)

    cfg = sub.add_parser("config", help="list an engine's settings and defaults")
    cfg.add_argument("--engine", choices=engines.names(), default=engines.names()[0])
    cfg.set_defaults(func=cmd_config)

    groups = {
        "study": sub.add_parser("study", help="sweeps over N, seeds and parameters, written as resumable CSV tables"),
        "plot": sub.add_parser("plot", help="figures drawn from saved study tables and trajectories"),
        "bench": sub.add_parser("bench", help="benchmarks: run time against error, cost against size"),
    }
    group_subs = {}
    for key, group_parser in groups.items():
        group_subs[key] = group_parser.add_subparsers(dest=f"{key}_command", metavar="WHICH")
        group_subs[key].required = True
    for name in SUBCOMMAND_MODULES:
        importlib.import_module(name).register(sub, group_subs)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, TypeError, StabilityError, SimulationError) as exc:
        print(f"swirl: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"swirl: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("swirl: interrupted; finished results are kept", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
