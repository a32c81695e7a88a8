"""The generic impact probe averaged over the impact's phase within a time step (``swirl bench accuracy``'s impact
errors of an engine that gives no probe of its own). CGS units.

``studies.engines.defaults.generic_impacts`` strikes one impact at one phase of the step: its gaps close in a
whole number of steps at dt = 2e-4 s (2 x 0.01 cm at 10 cm/s), so the disks touch at a step's end, where Bullet's
e_disk reads 0.005 (0.75 %) low; at every other phase it is the Scene's to 1e-15. As MuJoCo's own probe
(``swirl_mujoco.impacts.probe``: 8 phases at (j + 0.5) / 8 of a step) and the soft-disk engine's error tables,
:func:`phase_averaged_impacts` runs that same probe at phases (j + 0.5) / P of a step and averages. The probe is
not rewritten here: each run is ``generic_impacts`` on the entry seen through :class:`_Delayed`, which starts every
disk earlier on its straight free path (an undriven dish: nothing acts on a disk before it touches).

P = :data:`PHASES` = 64, not MuJoCo's 8: Bullet's disk-wall restitution falls by up to 9 % in a window of phases
1/16 of a step wide at dt = 2e-4 s (1/100 at 1e-3 s: a step that ends within its contact threshold of the face, 1e-4
cm, at 10 cm/s), which 8 phases weight 1/8 or miss (e_wall error 0.40 % or 0.24 % at 8 and 16 phases, 0.080 % at
32, 64 and 128); 64 phases put the mean within ~0.04 % of 128's at each dt of Bullet's bench family (measured on
the loaded 2-core machine, ~6 CPU s a config).

A benchmark's measurement, not a study's: no study run calls it, so it is no part of any engine's physics
fingerprint (``studies.physics``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from reference_dem import Scene
from studies.engines.defaults import generic_impacts

#: Impact phases averaged [-] (module docstring: 64 resolve Bullet's disk-wall window; MuJoCo's probe averages 8).
PHASES = 64
#: Those of ``swirl bench accuracy --quick`` (a smoke run of seconds) [-].
QUICK_PHASES = 8


def phase_fractions(phases: int | None = None) -> np.ndarray:
    """The impact phases (j + 0.5) / ``phases`` (default :data:`PHASES`), j = 0 .. phases - 1, as fractions of a
    step, shape (phases,)."""
    phases = PHASES if phases is None else phases
    return (np.arange(phases) + 0.5) / phases


class _Delayed:
    """An engine entry whose runs start ``lead`` seconds earlier on the disks' free paths: each initial position
    moved back by its velocity times ``lead`` [s], so every contact comes ``lead`` later. Only what
    ``generic_impacts`` asks of an entry (``simulate`` with ``initial`` states, ``wall_face``)."""

    def __init__(self, entry: Any, lead: float) -> None:
        self.entry, self.lead = entry, lead

    def wall_face(self, scene: Scene, config: Any, phi: float) -> float:
        return self.entry.wall_face(scene, config, phi)

    def simulate(self, scenes: Sequence[Scene], config: Any, *, initial: Sequence[dict], **kw: Any) -> list:
        earlier = [{**s, "pos": np.asarray(s["pos"]) - self.lead * np.asarray(s["vel"])} for s in initial]
        return self.entry.simulate(scenes, config, initial=earlier, **kw)


def phase_averaged_impacts(entry: Any, config: Any, stiffness: float | None = None,
                           phases: int | None = None) -> dict[str, float]:
    """``generic_impacts(entry, config, stiffness)`` averaged over ``phases`` (default :data:`PHASES`) impact
    phases within a step of ``config.dt`` [s]: ``e_disk``, ``e_wall`` (the means) and their relative errors
    ``e_disk_err``, ``e_wall_err`` against the Scene's closed forms, ``spin`` [rad/s] (the mean), and
    ``e_disk_spread``, ``e_wall_spread`` (the largest minus the least e over the phases: what a single impact can
    read)."""
    runs = [generic_impacts(_Delayed(entry, frac * config.dt), config, stiffness) for frac in phase_fractions(phases)]
    base = Scene() if stiffness is None else Scene(stiffness=stiffness)
    out: dict[str, float] = {}
    for kind in ("disk", "wall"):
        e = np.array([r[f"e_{kind}"] for r in runs])
        ref = base.restitution(kind)
        out[f"e_{kind}"] = float(e.mean())
        out[f"e_{kind}_err"] = abs(out[f"e_{kind}"] - ref) / ref
        out[f"e_{kind}_spread"] = float(e.max() - e.min())
    out["spin"] = float(np.mean([r["spin"] for r in runs]))
    return out
