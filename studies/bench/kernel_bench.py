"""``swirl bench kernel``: the soft-disk engine's compiled step against a minimal hand-written numba loop. CGS.

    swirl bench kernel [--quick] [--repeats 5] [--ns 37,1000,10000] [--laws viscous,spring] [--out DIR]

Same process, same start, same dt, same law (issue 32, target 3). For each N (the paper's dish at N = 37;
N = 1000 and 10^4 in dishes at the packing fraction of N = 32 in the paper's dish, as ``swirl bench scaling``
makes them: :func:`studies.bench.scaling_engines.scene_for`) a swirled state is made first (the compiled
engine's own run, ``SETTLE_PERIODS`` from the placement, untimed); then, interleaved, ``--repeats`` times:

* **force evaluation**: the project's ``accel`` (the generated per-law-pair module of
  reference_dem/dem/compiled/build.py, called ``reps`` times in its own ``repeat_accel`` loop) and the
  minimal loop's (:mod:`.kernel_minimal`), both at the start state with the neighbour list built; each
  includes the list's per-evaluation displacement test and the dish position;
* **whole step**: the project's ``run_verlet`` (what ``simulate`` runs in chunks: Verlet, forces, guards
  every ``check_every`` steps, no frames recorded) and the minimal loop's Verlet (no guards) over the same
  ``steps`` steps from copies of the same start.

Times are process CPU seconds (:func:`time.process_time`), quoted as ns per disk-step; ratios are project /
minimal, the median of the per-repeat ratios (each repeat times both back to back). The minimal loop's
forces at the start are compared with the project's (max |difference| / max |force| per component, which
must be <= 1e-12: the same arithmetic), and the positions after ``CHECK_STEPS`` steps too (the two summation
orders differ by round-off, which the dense packs' chaos amplifies over a run).

The arithmetic floor is issue 32's estimate: ~60-70 flops and ~0.5 sqrt/division per disk-step for the
paper's law, ~10 ns scalar on these machines (``FLOOR_NS``); the table gives each time over it.

Writes ``bench_kernel.csv`` (one row per N, law, implementation, part) and ``bench_kernel.md``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from reference_dem.atomic import save_csv
from reference_dem.starts import continue_state
from studies import engines
from studies.bench.common import bench_folder, machine_note, out_help, output, table, write_keeping_notes
from studies.bench.scaling_engines import SETTLE_PERIODS, scene_for
from studies.engines.dem import DEM as _ENTRY
from studies.table import git_revision

#: ``swirl bench kernel``
COMMAND = "kernel"
HELP = "soft-disk engine: the compiled step and force evaluation against a minimal hand-written numba loop"
DEM = _ENTRY.name
NS, QUICK_NS = (37, 1000, 10000), (37, 300)
LAWS = ("viscous", "spring")
#: Issue 32's scalar arithmetic floor of the paper's law [ns per disk-step].
FLOOR_NS = 10.0
#: CPU seconds aimed at per timed call, and the bounds of its length.
BUDGET_S, QUICK_BUDGET_S = 0.12, 0.02
#: Steps after which the two loops' positions are compared (short: the pack's chaos amplifies round-off).
CHECK_STEPS = 200
#: The minimal forces must equal the project's to this (max |difference| / max |value|).
FORCE_REL = 1e-12


def _km():  # noqa: ANN202 - the yardstick module
    """studies.bench.kernel_minimal, imported when the bench runs: it imports numba (an optional dependency) at
    its top, and this module is imported whenever the command line is built (every ``swirl`` command), which
    then paid numba's import (~1 s) before its first note (tests/studies/test_cli_imports.py)."""
    from studies.bench import kernel_minimal

    return kernel_minimal


def _start(n: int, law: str):
    """The scene, config and a swirled lab-frame State at t = 0 (the compiled engine's own run)."""
    from reference_dem import placement

    engine = engines.get(DEM)
    cfg = engine.default_config().replace(backend="numba", tangential=law)
    scene = scene_for(n)
    pos, vel = placement.initial_state(scene, 0)
    steps = int(round(SETTLE_PERIODS * scene.period / cfg.dt))
    tr = engine.simulate_one(scene, cfg, periods=steps * cfg.dt / scene.period, seed=0,
                             initial={"pos": pos, "vel": vel}, fields=("vel", "angle", "spin"))
    return scene, cfg, continue_state(tr)


class Project:
    """The engine's compiled path at one start (Layout + the generated module's kernels)."""

    def __init__(self, scene, cfg, st) -> None:  # noqa: ANN001
        from reference_dem.dem.compiled.engine import CompiledPath

        self.path = CompiledPath([scene], cfg, [st], sample_every=10**9)
        self.q0, self.v0, self.a0 = self.path.q.copy(), self.path.v.copy(), self.path.a.copy()
        self.lay = self.path.lay
        self.cfg = cfg

    def forces(self) -> np.ndarray:
        lay = self.lay
        out, _ = lay.accel(0.0, self.q0.copy(), self.v0.copy(), lay.pstate.copy(), lay.wstate.copy(), False)
        return out

    def force_reps(self, reps: int) -> None:
        lay, q, v = self.lay, self.q0.copy(), self.v0.copy()
        lay.kernels.repeat_accel(reps, 0.0, q, v, np.empty_like(q), lay.system, lay.offsets, lay.radius,
                                 lay.uniform_r, lay.inv_m, lay.inv_i, lay.inner, lay.drive, lay.omega, lay.cn,
                                 lay.ct, lay.skin, lay.ref, lay.nl, lay.pi, lay.pj, lay.pstate.copy(),
                                 lay.wstate.copy(), lay.fbuf, lay.qc.copy(), lay.dc.copy())

    def steps(self, k1: int) -> np.ndarray:
        """k1 steps from the start (a fresh copy); positions (M, 2) after them."""
        p, lay = self.path, self.lay
        q, v, a = self.q0.copy(), self.v0.copy(), self.a0.copy()
        m, nl = lay.m, lay.nl.copy()
        res = lay.kernels.run_verlet(
            0, k1, p.dt, q, v, a, lay.system, lay.offsets, lay.radius, lay.uniform_r, lay.inv_m, lay.inv_i,
            lay.inner, lay.escape2, lay.max_depth, lay.drive, lay.omega, lay.cn, lay.ct, lay.skin, lay.ref.copy(),
            nl, lay.pi, lay.pj, lay.pstate.copy(), lay.wstate.copy(), lay.fbuf, lay.qc.copy(),
            lay.dc.copy(), self.cfg.check_every, p.every, np.array([0, 10**12], np.int64), np.empty((0, m, 2)),
            np.empty((0, m, 2)), np.empty((0, m)), np.empty((0, m)), p.ang0, p.spin0)
        if res[1]:
            raise RuntimeError(f"the project's run stopped: guard code {res[1]}")
        self.builds = int(nl[1] - lay.nl[1])  # neighbour-list builds of this run
        return q[:, :2]


class Minimal:
    """The minimal loop (:mod:`.kernel_minimal`) of ``law`` at the same start."""

    def __init__(self, scene, cfg, st, law: str) -> None:  # noqa: ANN001
        from reference_dem.dem.laws import TANGENTIAL_LAWS

        self.spring = law == "spring"
        self.c = _km().coefficients(scene, cfg, lambda kind: TANGENTIAL_LAWS[law].coefficients(scene, cfg, kind))
        self.n = n = scene.n
        self.s0 = [np.ascontiguousarray(a, dtype=float) for a in (st.pos[:, 0], st.pos[:, 1], st.angle,
                                                                  st.vel[:, 0], st.vel[:, 1], st.spin)]
        self.cap = 8 * n + 16
        self.pi, self.pj = np.empty(self.cap, np.int64), np.empty(self.cap, np.int64)
        self.refx, self.refy = np.empty(n), np.empty(n)
        x, y = self.s0[0], self.s0[1]
        xd, yd, _, _ = _km()._dish(0.0, self.c)
        self.np0 = _km().build(x, y, xd, yd, self.c, self.refx, self.refy, self.pi, self.pj)
        assert self.np0 >= 0, "pair capacity"
        # the spring's state at the start: no contact has history; positions accepted at t = 0 (as the engine)
        self.hist0 = (np.zeros((self.cap, 2)), np.zeros((n, 2)), x.copy(), y.copy(), self.s0[2].copy(),
                      np.array([xd, yd]))
        self.a0 = self._accel(*self.s0)

    def _list(self) -> tuple:
        return self.refx.copy(), self.refy.copy(), self.pi.copy(), self.pj.copy(), self.np0

    def _hist(self) -> tuple:
        return tuple(a.copy() for a in self.hist0)

    def _accel(self, x, y, th, vx, vy, w):  # noqa: ANN001, ANN202
        a = (np.empty(self.n), np.empty(self.n), np.empty(self.n))
        if self.spring:
            _km().spring_forces(0.0, x, y, th, vx, vy, w, *a, self.c, *self._list(), *self._hist(), False)
        else:
            _km().viscous_forces(0.0, x, y, vx, vy, w, *a, self.c, *self._list())
        return a

    def forces(self) -> np.ndarray:
        return np.stack(self._accel(*self.s0), axis=1)

    def force_reps(self, reps: int) -> None:
        x, y, th, vx, vy, w = self.s0
        a = (np.empty(self.n), np.empty(self.n), np.empty(self.n))
        if self.spring:
            _km().spring_repeat(reps, 0.0, x, y, th, vx, vy, w, *a, self.c, *self._list(), *self._hist())
        else:
            _km().viscous_repeat(reps, 0.0, x, y, vx, vy, w, *a, self.c, *self._list())

    def steps(self, k1: int) -> np.ndarray:
        x, y, th, vx, vy, w = (a.copy() for a in self.s0)
        ax, ay, aw = (a.copy() for a in self.a0)
        if self.spring:
            _km().spring_run(0, k1, x, y, th, vx, vy, w, ax, ay, aw, self.c, *self._list(), *self._hist())
        else:
            _km().viscous_run(0, k1, x, y, th, vx, vy, w, ax, ay, aw, self.c, *self._list())
        return np.stack([x, y], axis=1)


def _cpu(fn, *args) -> float:  # noqa: ANN001
    t0 = time.process_time()
    fn(*args)
    return time.process_time() - t0


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-300))


def _calibrate(impl, n: int, budget: float) -> tuple[int, int]:  # noqa: ANN001
    """(force reps, steps) near ``budget`` CPU seconds each (compiles / loads the kernels first)."""
    impl.force_reps(2)
    impl.steps(2)
    per_force = max(_cpu(impl.force_reps, 50) / 50, 1e-8)
    per_step = max(_cpu(impl.steps, 50) / 50, 1e-8)
    return int(min(10**6, max(20, budget / per_force))), int(min(10**6, max(20, budget / per_step)))


def measure(n: int, law: str, repeats: int, budget: float, progress=print) -> list[dict]:  # noqa: ANN001
    """The rows of one N and law (see the module docstring)."""
    scene, cfg, st = _start(n, law)
    proj, mini = Project(scene, cfg, st), Minimal(scene, cfg, st, law)
    fp, fm = proj.forces(), mini.forces()
    force_rel = max(_rel(fm[:, c], fp[:, c]) for c in range(3))
    if not force_rel <= FORCE_REL:
        raise AssertionError(f"N = {n} {law}: the minimal loop's forces differ from the project's by "
                             f"{force_rel:.3g} relative (> {FORCE_REL:g}): not the same arithmetic")
    reps, steps = _calibrate(proj, n, budget)
    _calibrate(mini, n, budget)
    times: dict[tuple[str, str], list[float]] = {}
    for r in range(repeats):
        pairs = [("project", proj), ("minimal", mini)]
        for name, impl in pairs if r % 2 == 0 else pairs[::-1]:  # alternate who goes first
            times.setdefault((name, "force evaluation"), []).append(_cpu(impl.force_reps, reps) / reps)
            times.setdefault((name, "whole step"), []).append(_cpu(impl.steps, steps) / steps)
    pos_rel = float(np.abs(mini.steps(CHECK_STEPS) - proj.steps(CHECK_STEPS)).max()) / scene.disk_radius
    proj.steps(steps)
    builds = proj.builds / steps
    listed = int(proj.lay.nl[0])
    touching = int(np.count_nonzero(np.hypot(*(proj.q0[proj.lay.pi[:listed], :2]
                                                - proj.q0[proj.lay.pj[:listed], :2]).T) < 2 * scene.disk_radius))
    rows = []
    for part in ("force evaluation", "whole step"):
        p, m = times[("project", part)], times[("minimal", part)]
        ratio = statistics.median(a / b for a, b in zip(p, m, strict=True))
        for name, ts in (("project", p), ("minimal", m)):
            ns = [t / n * 1e9 for t in ts]
            rows.append(dict(n=n, law=law, impl=name, part=part, ns_per_disk_step=statistics.median(ns),
                             ns_min=min(ns), ns_max=max(ns), over_floor=statistics.median(ns) / FLOOR_NS,
                             project_over_minimal=ratio, repeats=repeats, calls=reps if part[0] == "f" else steps,
                             dt=cfg.dt, force_rel_diff=force_rel, pos_diff_over_r=pos_rel,
                             builds_per_1000_steps=1000 * builds,
                             listed_pairs_per_disk=listed / n, touching_pairs_per_disk=touching / n,
                             git_rev=git_revision()))
        progress(f"  N = {n} {law} {part}: project {rows[-2]['ns_per_disk_step']:.1f}, minimal "
                 f"{rows[-1]['ns_per_disk_step']:.1f} ns/disk-step, ratio {ratio:.2f}")
    return rows


def write_md(path: Path, df: pd.DataFrame, argv: str, elapsed: float, load0: str, load1: str) -> None:
    wide = df.pivot_table(index=["n", "law", "part"], columns="impl", values="ns_per_disk_step",
                          sort=False).reset_index()
    extra = df[df.impl == "project"].set_index(["n", "law", "part"])
    key = list(zip(wide.n, wide.law, wide.part, strict=True))
    wide["project / minimal"] = [extra.loc[k, "project_over_minimal"] for k in key]
    wide["project / floor"] = wide["project"] / FLOOR_NS
    wide["minimal / floor"] = wide["minimal"] / FLOOR_NS
    checks = df[(df.impl == "project") & (df.part == "whole step")][
        ["n", "law", "force_rel_diff", "pos_diff_over_r", "listed_pairs_per_disk", "touching_pairs_per_disk",
         "builds_per_1000_steps", "calls", "dt"]]
    lines = [
        "# The compiled soft-disk kernel against a minimal hand-written numba loop",
        "",
        f"Command: `nice -n 10 swirl bench kernel {argv}`; git revision {git_revision()}; {elapsed:.0f} s.",
        f"Machine: {load0} at the start, {load1} at the end (shared with other jobs: absolute times scatter; "
        "each ratio is the median of per-repeat ratios, both loops timed back to back in each repeat).",
        "",
        "Process CPU time, ns per disk-step, medians of interleaved repeats. *project*: the engine's compiled "
        "path (the generated module of reference_dem/dem/compiled/build.py); *minimal*: "
        "studies/bench/kernel_minimal.py (structure of arrays, scalar coefficients, its own Verlet list, "
        "one pass over the pairs, no guards). Force evaluation: `accel` at the start state (list displacement "
        "test and dish included); whole step: `run_verlet` (guards every check_every steps, no frames) against "
        "the minimal Verlet loop, same start, same dt. Floor: issue 32's scalar estimate, "
        f"{FLOOR_NS:g} ns per disk-step.",
        "",
        table(wide),
        "",
        "Same arithmetic: `force_rel_diff` is max |a_minimal - a_project| / max |a_project| at the start (per "
        f"component, the largest; must be <= {FORCE_REL:g}); `pos_diff_over_r` the positions' largest "
        f"difference after {CHECK_STEPS} steps from the start, in disk radii (round-off of the two summation "
        "orders, amplified by the pack's chaos); pairs per disk at the start: listed (within 2 r + skin) and "
        "touching; the project's neighbour-list builds per 1000 steps of the timed run; `calls`: steps per "
        "timed run.",
        "",
        table(checks),
    ]
    write_keeping_notes(path, "\n".join(lines))


def _int_list(text: str) -> tuple[int, ...]:
    try:
        ns = tuple(int(x) for x in text.split(","))
    except ValueError:
        ns = ()
    if not ns or any(n < 2 or n > 10**5 for n in ns):
        raise argparse.ArgumentTypeError(f"a comma list of integers in 2..100000, got {text!r}")
    return ns


def _laws(text: str) -> tuple[str, ...]:
    laws = tuple(text.split(","))
    if not laws or any(law not in LAWS for law in laws):
        raise argparse.ArgumentTypeError(f"a comma list of {', '.join(LAWS)}, got {text!r}")
    return laws


def add_arguments(p: argparse.ArgumentParser) -> None:
    from studies.options import REPEATS

    p.add_argument("--quick", action="store_true", help="seconds-long smoke run (N = 37, 300), *_quick files")
    p.add_argument("--repeats", type=REPEATS, default=5, help="interleaved repeats, median quoted (default 5)")
    p.add_argument("--ns", type=_int_list, default=None, help="comma list of N (default 37,1000,10000)")
    p.add_argument("--laws", type=_laws, default=LAWS, help=f"comma list of {', '.join(LAWS)} (default all)")
    p.add_argument("--out", default=str(bench_folder("dem")), help=out_help("dem"))


def run(args: argparse.Namespace) -> int:
    from reference_dem.dem.compiled import numba_available

    if not numba_available():
        print("swirl: error: numba is not installed (pip install -e '.[fast]')", file=sys.stderr)
        return 2
    out, prefix = output(args.out, "bench_kernel", args.quick)
    ns = args.ns or (QUICK_NS if args.quick else NS)
    t0, load0 = time.perf_counter(), machine_note()
    rows: list[dict] = []
    for law in args.laws:
        for n in ns:
            rows += measure(n, law, args.repeats, QUICK_BUDGET_S if args.quick else BUDGET_S,
                            progress=lambda s: print(s, file=sys.stderr))
            save_csv(pd.DataFrame(rows), out / f"{prefix}.csv", index=False)  # kept if interrupted
    df = pd.DataFrame(rows)
    argv = " ".join(a for a in (("--quick" if args.quick else ""), f"--repeats {args.repeats}",
                                f"--ns {','.join(map(str, ns))}", f"--laws {','.join(args.laws)}") if a)
    write_md(out / f"{prefix}.md", df, argv, time.perf_counter() - t0, load0, machine_note())
    print(f"wrote {out / prefix}.csv/.md", file=sys.stderr)
    return 0
