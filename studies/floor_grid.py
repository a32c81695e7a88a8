"""The floor study's grid of floor friction and rolling resistance, and its line styles: shared by the study
(:mod:`studies.floor`) and its confrontation figure (:mod:`studies.floor_plane`), which import it, not each
other."""

from __future__ import annotations

#: Floor friction mu_floor of the cells [-] (studies.floor's docstring).
MU_FLOORS = (0.0, 0.05, 0.1, 0.2, 0.5)
#: Rolling resistance mu_roll of the rolling cells [-]: the torque cap over R |F_N|.
MU_ROLLS = (0.002, 0.01)
#: Line style per rolling resistance (0: none).
ROLL_STYLES = {0.0: "-", 0.002: "--", 0.01: ":"}
#: Marker fill per rolling resistance (0: none), where points stand without a line (fig_floor_plane.png).
ROLL_FILLS = {0.0: "full", 0.002: "left", 0.01: "none"}
