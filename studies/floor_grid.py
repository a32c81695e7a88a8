"""The floor study's grid of floor friction and rolling resistance, and its line styles: shared by the study
(:mod:`studies.floor`) and its confrontation figure (:mod:`studies.floor_plane`), which import it, not each
other."""

from __future__ import annotations

import re

#: Floor friction mu_floor of the cells [-] (studies.floor's docstring).
MU_FLOORS = (0.0, 0.05, 0.1, 0.2, 0.5)
#: Rolling resistance mu_roll of the rolling cells [-]: the torque cap over R |F_N|.
MU_ROLLS = (0.002, 0.01)
#: Line style per rolling resistance (0: none).
ROLL_STYLES = {0.0: "-", 0.002: "--", 0.01: ":"}
#: Marker fill per rolling resistance (0: none), where points stand without a line (fig_floor_plane.png).
ROLL_FILLS = {0.0: "full", 0.002: "left", 0.01: "none"}


def cell_name(mu_floor: float, mu_roll: float = 0.0, locked: bool = False) -> str:
    return f"mu{mu_floor:g}" + (f"_roll{mu_roll:g}" if mu_roll else "") + ("_locked" if locked else "")


#: The floor frictions an off-grid cell may have (module docstring, "Other floor frictions") [-].
MU_FLOOR_RANGE = (0.0, 1.0)
_CELL_NAME = re.compile(r"mu([0-9.]+)(?:_roll([0-9.]+))?(_locked)?")


def parse_cell(name: str) -> tuple[float, float] | None:
    """(mu_floor, mu_roll) of a cell name off the grid (module docstring), None for a name not of that form; a
    ValueError naming ``--only`` and the allowed range for a floor friction outside it."""
    m = _CELL_NAME.fullmatch(name)
    if m is None:
        return None
    rule = (f"--only {name}: a cell at another floor friction is mu<m>[_roll<r>][_locked] with "
            f"{MU_FLOOR_RANGE[0]:g} <= m <= {MU_FLOOR_RANGE[1]:g} written as %g writes it (e.g. mu0.15) and r one "
            f"of the grid's {', '.join(f'{r:g}' for r in MU_ROLLS)}, not at m = 0")
    try:
        mu, roll = float(m.group(1)), float(m.group(2) or 0.0)
    except ValueError:
        raise ValueError(rule) from None
    if (not MU_FLOOR_RANGE[0] <= mu <= MU_FLOOR_RANGE[1] or (roll and (roll not in MU_ROLLS or mu == 0.0))
            or cell_name(mu, roll, bool(m.group(3))) != name):
        raise ValueError(rule)
    return mu, roll
