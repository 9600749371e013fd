"""The explorer's constants: frame rate, the drawn link's resolution, the runs it simulates, colours, the shows.

One owner for each: every module of :mod:`cablelink.server.scene` imports them from here (and
``cablelink.server.scene`` re-exports them).
"""
from __future__ import annotations

import numpy as np

from cablelink.solver.parameters import ParameterError
from cablelink.solver.simulation import DEFAULT_ZETA

from .. import scene_geometry as geo
from .. import sim_adapter

FPS = 30.0
LINK_SEGMENTS = 30
N_MODES = 5
TRACE_POINTS = 120          # rolling window of the live tip/tension plot
TRACE_HZ = 6.0              # how often the live plot is resent
STATUS_HZ = 6.0             # how often tension labels and the status text are resent
DEFAULT_SCENARIO = "tang2021-steel"
#: browsers served at once (a class of 30 with room for the teacher's spares); `cablelink serve --max-viewers`
MAX_CLIENTS = 60
#: largest websocket message a browser may send (control updates are a few hundred bytes)
MAX_MESSAGE_BYTES = 1 << 20
PING_INTERVAL_S = 10.0
PING_TIMEOUT_S = 20.0
#: simulated seconds per real second of the manoeuvre and the free vibration at speed 1 (the cables
#: swap 5-6 times a second in real time: slowed four times, a class can follow each swap)
SLOW_MOTION = 0.25
#: the FE mesh that draws the mode shapes of a rig with located effects (24 elements: 14 ms, drawing only)
FE_DRAW_ELEMENTS = 24
#: live plot of a simulated run: at most this many samples sent (a 6 s run at 100 Hz is 600)
RUN_PLOT_POINTS = 200
#: the explorer's simulated runs (the manoeuvre, the free vibration, the shaped pair): time [s], output rate [Hz]
RUN_DURATION_S = 6.0
RUN_FS = 100.0
#: viser 1.1's client draws a plotly figure PLOT_ASPECT x the panel's width tall (height/width, despite
#: its docstring): 0.55 of a 364 px panel is 200 px, leaving the Lesson tab's sliders in view at 1024x768
PLOT_ASPECT = 0.55
#: the live tip/tension plot's width/height (uPlot): 364 px wide, 130 px tall, in view at 1024x768 under the
#: Lesson tab's k, T0 and mp sliders
LIVE_PLOT_ASPECT = 2.8
#: points of each drawn cable (a slack one is a curve)
CABLE_POINTS = 12
#: the followers' camera copied from the teacher's at most this often [Hz]
CAMERA_SHARE_HZ = 10.0

LINK_COLOR = (40, 90, 200)
PAYLOAD_COLOR = (235, 150, 20)
MASS_COLOR = (20, 150, 60)
HINGE_COLOR = (200, 30, 170)
#: the markers of the further stations (Rig.stations) by kind: the first point mass's and hinge's colours again
STATION_COLORS = {"point_mass": MASS_COLOR, "hinge": HINGE_COLOR, "ground_spring": (90, 90, 90),
                  "band": (240, 190, 30)}
SLACK_COLOR = np.array(geo.SLACK_COLOR, np.uint8)

#: what the scene animates (the "show" control)
SHOWS = ["manoeuvre", "free vibration"] + [f"mode {i}" for i in range(1, N_MODES + 1)]


def default_zeta(scenario: str = DEFAULT_SCENARIO) -> float:
    """The scenario's damping ([damping] zeta, the first if one per mode), else the simulator's default."""
    try:
        z = sim_adapter.scenario_zeta(scenario)
    except ParameterError:
        z = DEFAULT_ZETA                         # the simulator's default, its one owner
    z = z[0] if isinstance(z, (list, tuple)) else z
    return float(min(max(z, 0.0), 0.2))
