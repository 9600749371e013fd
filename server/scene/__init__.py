"""The 3D explorer: a viser scene of the rig, per-browser controls, live plots, animation.

Every browser gets its own controls, scene and plots (``client.gui`` and
``client.scene`` from ``on_client_connect``): thirty students can each move
their sliders. One animation thread ticks every playing client at 30 fps.

Geometry (z up, the manipulator turns about z in the horizontal plane):
the hub at the origin with its rigid bar along y (cable anchors at y = +-D),
the link along x in the hub's rotating frame with its deflection v(s) along
y, the payload box at the tip, the two cables from the anchors to the tip.
Deflections are drawn magnified by the factor shown in the scene.

Safety: the share-URL tunnel is disabled (``request_share_url`` overridden,
button hidden), and a taken port is an error, never a silent move.

Limits on visitors (issue 16): at most ``max_clients`` browsers get an explorer (the
next one sees a message saying the class is full, not a blank page); a websocket
message above :data:`MAX_MESSAGE_BYTES` closes that browser's connection (viser's
own limit is 50 MB); a browser that does not answer the keep-alive ping within
:data:`PING_TIMEOUT_S` is dropped; each browser's control changes are coalesced
(:meth:`ClientExplorer.recompute`: one computation at a time, then only the latest
value), so one browser flooding slider events costs the others nothing but its one
thread.

The modules, one object each (pure geometry is :mod:`cablelink.server.scene_geometry`):

- :mod:`.config`: constants (frame rate, the runs simulated, colours, shows) and the default damping;
- :mod:`.hints`: the hover explanation of every control;
- :mod:`.messages`: what a student reads: refusals (cause, what to do), hints, the controls' ranges;
- :mod:`.hub`: :class:`ExplorerServer`, the viser server, its client registry, the animation thread;
- :mod:`.explorer`: :class:`ClientExplorer`, one browser's explorer composed of the parts below (each owns its
  state and handles; the parts talk through the explorer's methods), the rig shown and its coalesced recompute;
- :mod:`.handles`: what the parts share: the record of what was sent to each handle, the explorer's flat names;
- :mod:`.controls`: :class:`~.controls.Controls`, the panel, the inputs and their callbacks, the rig they describe;
- :mod:`.sliders`: the sliders' ranges, steps, scales and the typed-value limits, read from the table of rules;
- :mod:`.station_controls`: :class:`~.station_controls.StationControls`, the Located tab's further stations;
- :mod:`.teacher`: teacher mode, the server's side (:class:`~.teacher.TeacherHub`) and one browser's
  (:class:`~.teacher.TeacherRole`: leading, following, the badge, the Class tab);
- :mod:`.clock`: :class:`~.clock.AnimationClock`, play, pause, the time, the run animated, the state drawn at a time;
- :mod:`.figures`: :class:`~.figures.Figures`, the frequency figure, the live plot, the status line and tables;
- :mod:`.picker`: :class:`~.picker.ShaperPicker`, the shaper picker (shaped and unshaped runs, residual, curve);
- :mod:`.objects`: :class:`~.objects.SceneObjects`, the scene's objects (link, payload, cables, the translucent
  ghost), the camera's framing, the drawn magnification.

Every name used elsewhere is importable from ``cablelink.server.scene``.
"""
from __future__ import annotations

from cablelink.solver.scenario import load_scenario

from .config import (CABLE_POINTS, CAMERA_SHARE_HZ, DEFAULT_SCENARIO, FE_DRAW_ELEMENTS, FPS, LINK_SEGMENTS,
                     LIVE_PLOT_ASPECT, MAX_CLIENTS, MAX_MESSAGE_BYTES, N_MODES, PING_INTERVAL_S, PING_TIMEOUT_S, PLOT_ASPECT,
                     RUN_DURATION_S, RUN_FS, RUN_PLOT_POINTS, SHOWS, SLOW_MOTION, STATUS_HZ, TRACE_HZ, TRACE_POINTS,
                     default_zeta)
from .explorer import ClientExplorer
from .hints import HINTS
from .hub import ExplorerServer
from .objects import GHOST_OPACITY, cable_tensions, newtons
from .picker import SHAPER_INTRO, SHAPER_MODEL_MODES, OnceEach, _sensitivity_curve, _shaped_pair, shaper_modes_of

#: the former name of :func:`default_zeta` (benchmarks/bench_shaping.py)
_default_zeta = default_zeta

__all__ = ["CABLE_POINTS", "CAMERA_SHARE_HZ", "DEFAULT_SCENARIO", "FE_DRAW_ELEMENTS", "FPS", "GHOST_OPACITY", "HINTS",
           "LINK_SEGMENTS", "LIVE_PLOT_ASPECT", "MAX_CLIENTS", "MAX_MESSAGE_BYTES", "N_MODES", "PING_INTERVAL_S", "PING_TIMEOUT_S",
           "PLOT_ASPECT", "RUN_DURATION_S", "RUN_FS", "RUN_PLOT_POINTS", "SHAPER_INTRO", "SHAPER_MODEL_MODES", "SHOWS",
           "SLOW_MOTION", "STATUS_HZ", "TRACE_HZ", "TRACE_POINTS", "ClientExplorer", "ExplorerServer", "OnceEach",
           "_default_zeta", "_sensitivity_curve", "_shaped_pair", "cable_tensions", "default_zeta", "load_scenario",
           "newtons", "shaper_modes_of"]
