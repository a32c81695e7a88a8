"""The stress test's classifier: how one run is judged, and the engine calls every section shares. CGS units.

A run is **unstable** (NaN, a disk out of the dish, an overlap deeper than ``OVERLAP_UNSTABLE`` r, or
energy growing past ``ENERGY_GROWTH`` in an undriven dish), **inaccurate** (stable, but an error above
``ACCURACY_THRESHOLD`` or an overlap deeper than ``OVERLAP_INACCURATE`` r) or **accurate**; ``refused`` is
what the engine's own guard will not run. Overlaps are fractions of the disk radius r.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from reference_dem import Scene, SimulationError, StabilityError
from reference_dem.placement import initial_state
from studies import engines

OVERLAP_UNSTABLE = 0.2
OVERLAP_INACCURATE = 0.05
ACCURACY_THRESHOLD = 0.02
ENERGY_GROWTH = 1.01
PAPER_Y = Scene().stiffness
CLASSES = ("accurate", "inaccurate", "unstable", "refused")
CLASS_COLOURS = {"accurate": "#2e8b57", "inaccurate": "#f0a500", "unstable": "#c0392b", "refused": "#888888"}


def has_field(config_or_class: Any, name: str) -> bool:
    return name in {f.name for f in dataclasses.fields(config_or_class)}


def make_config(engine: str, force: bool, **overrides: Any) -> Any:
    """Engine ``engine``'s default config with ``force`` (if the config has it) and ``overrides`` (e.g. dt,
    integrator)."""
    e = engines.get(engine)
    forced = {"force": force} if has_field(e.config_class, "force") else {}
    return e.make_config(**forced, **overrides)


def guard_verdict(engine: str, config: Any, scene: Scene) -> tuple[str, float]:
    """("allowed" | "refused", the guard's dt limit [s]) of the engine's validate() without force."""
    cfg = dataclasses.replace(config, force=False) if has_field(config, "force") else config
    limit = engines.get(engine).guard_limit(scene, cfg)
    try:
        cfg.validate(scene)
    except StabilityError:
        return "refused", limit
    return "allowed", limit


def run_batch(
    engine: str,
    scenes: Sequence[Scene],
    config: Any,
    *,
    duration: float | None = None,
    periods: float | None = None,
    seeds: Sequence[int],
    initial: Sequence[dict | None] | None = None,
    sample_dt: float = 2e-4,
    progress=None,  # noqa: ANN001
) -> list:
    """Run ``scenes`` for ``periods`` drive periods (or ``duration`` [s]) with a frame every ~``sample_dt``
    [s]; per scene its Trajectory (vel, spin recorded) or the SimulationError that stopped it (the engine's
    one behaviour: a failing system costs only itself)."""
    if periods is None:
        periods = duration / scenes[0].period
    every = max(1, round(sample_dt / config.dt))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return engines.get(engine).simulate(list(scenes), config, periods=periods, seeds=list(seeds),
                                            initial=initial, sample_every=every, fields=("vel", "spin"),
                                            progress=progress)  # fmt: skip


def max_overlap(traj) -> float:  # noqa: ANN001
    """Deepest disk-disk or disk-wall overlap over all frames, as a fraction of the disk radius."""
    from reference_dem.observables import overlap_series

    ov = overlap_series(traj)
    deepest = max(float(np.max(ov["max_overlap_disk"])), float(np.max(ov["max_overlap_wall"])))
    return max(deepest, 0.0) / traj.scene.disk_radius


def kinetic(traj) -> np.ndarray:  # noqa: ANN001
    """Dish-frame kinetic energy (translation + rotation) per frame [erg], shape (frames,)."""
    from reference_dem.observables import energy_series

    e = energy_series(traj)
    return e["kinetic_dish"] + e.get("rotational", 0.0)


def random_velocities(scene: Scene, seed: int, speed: float = 20.0) -> dict:
    """The placement of ``seed`` with Gaussian velocities of rms ``speed`` [cm/s]: an undriven start."""
    pos, _ = initial_state(scene, seed)
    rng = np.random.default_rng(1000 + seed)
    return {"pos": pos, "vel": rng.normal(scale=speed / math.sqrt(2), size=(scene.n, 2))}


def stability_class(result, *, undriven: bool = False) -> tuple[str, str, float, float]:  # noqa: ANN001
    """(class, reason, max overlap / r, energy ratio) of one run's Trajectory or SimulationError."""
    if isinstance(result, SimulationError):
        return "unstable", str(result).split(" (system")[0], math.nan, math.nan
    ov = max_overlap(result)
    ratio = math.nan
    if undriven:
        ke = kinetic(result)
        ratio = float(np.max(ke) / ke[0]) if ke[0] > 0 else math.nan
        if not np.isfinite(ke).all() or ratio > ENERGY_GROWTH:
            return "unstable", f"undriven kinetic energy grew x{ratio:.3g}", ov, ratio
    if not math.isfinite(ov) or ov > OVERLAP_UNSTABLE:
        return "unstable", f"overlap {ov:.3g} r > {OVERLAP_UNSTABLE} r", ov, ratio
    return "ok", "", ov, ratio


def drive_class(result) -> tuple[str, str, float]:  # noqa: ANN001
    """(class, reason, max overlap / r) of a driven run: a stable run deeper than OVERLAP_INACCURATE is
    inaccurate."""
    cls, reason, ov, _ = stability_class(result)
    if cls == "ok" and ov > OVERLAP_INACCURATE:
        return "inaccurate", f"overlap {ov:.3g} r > {OVERLAP_INACCURATE} r", ov
    return ("accurate" if cls == "ok" else cls), reason, ov


def impact_class(imp: dict[str, float], spin_ref: float | None) -> tuple[str, str, dict[str, float]]:
    """(class, reason, errors) of the two-body probe ``imp`` (Engine.impacts) against the converged spin."""
    if spin_ref is None:
        spin_err = math.nan
    else:
        spin_err = abs(imp["spin"] - spin_ref) / abs(spin_ref) if math.isfinite(imp["spin"]) else math.inf
    errs = {"e_disk_err": imp["e_disk_err"], "e_wall_err": imp["e_wall_err"], "spin_err": spin_err}
    checked = {k: v for k, v in errs.items() if spin_ref is not None or k != "spin_err"}
    if not all(math.isfinite(v) for v in checked.values()):
        return "unstable", "two-body impact blew up", errs
    if max(imp["e_disk"], imp["e_wall"]) > 1.0:
        return "unstable", f"a two-body impact gains energy (e = {max(imp['e_disk'], imp['e_wall']):.3g})", errs
    worst = max(checked, key=checked.get)
    if errs[worst] > ACCURACY_THRESHOLD:
        return "inaccurate", f"{worst} = {errs[worst]:.2g} > {ACCURACY_THRESHOLD}", errs
    return "accurate", "", errs
