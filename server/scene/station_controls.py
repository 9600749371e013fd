"""The Located tab's further stations (issue 22 item 3): any number of located effects beyond the first point
mass and hinge, each a folder of sliders from its kind's rules.

An "add a station" dropdown of the kinds (:data:`cablelink.solver.stations.STATION_KINDS`) and its button add a
folder per station with a slider per field (:func:`~.sliders.station_sliders`, from
:func:`cablelink.solver.stations.slider_descriptions`: the range in units of the field's scale, worked out for
the scenario's rig) and a remove button; the rig the controls describe carries them as ``Rig.stations``
(:func:`~.controls.rig_from_values`). The part owns its entries and handles; what it needs of the explorer is
passed in: the callback after a change, the guard that undoes a follower's own change, the rig that scales
the sliders.
"""
from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from cablelink.solver.stations import STATION_KINDS, StationKind, station_from_dict

from .sliders import SliderSpec, station_sliders

__all__ = ["StationEntry", "StationControls", "initial_station"]

#: the hover explanations of the part's controls
STATION_HINTS = {
    "kind": "The kind of located effect the button adds: a point mass with its rotary inertia, a rotational hinge, "
            "a transverse spring to the ground, a band of other EI and rho (solver/stations.py).",
    "add": "Add a station of the kind chosen above: a folder of its sliders appears below (any number of them).",
    "remove": "Remove this station from the link.",
}


def initial_station(kind: str, sliders: dict[str, SliderSpec]) -> dict:
    """A new station's fields [SI]: each slider at the middle of its range (a point station at half the link)."""
    return {"kind": kind, **{name: spec.value(0.5 * (spec.low + spec.high)) for name, spec in sliders.items()}}


@dataclass
class StationEntry:
    """One station's folder: its ``kind``, its sliders (field -> (handle, spec)), its remove button."""

    kind: str
    folder: object
    sliders: dict = field(default_factory=dict)
    remove_button: object = None

    def values(self) -> dict:
        """The station's JSON form (SI; ``inf`` as None): what a follower copies."""
        out: dict = {"kind": self.kind}
        for name, (handle, spec) in self.sliders.items():
            v = spec.value(float(handle.value))
            out[name] = None if math.isinf(v) else v
        return out

    def station(self) -> StationKind:
        return station_from_dict(self.values())


class StationControls:
    """The further stations of one browser: their folders, their values, the stations of the rig."""

    def __init__(self, gui, *, changed: Callable[[], None], guarded: Callable, scale_rig: Callable):
        self.gui = gui
        self._changed = changed          # after a change of the stations: the explorer recomputes
        self._guarded = guarded          # a follower's own change undone (Controls.guarded)
        self._scale_rig = scale_rig      # the rig whose L, rho, EI scale the sliders (the scenario's)
        self._lock = threading.RLock()    # one folder built at a time (viser's container context is one slot)
        self.entries: list[StationEntry] = []
        self.locked = False

    def build(self):
        """The dropdown, the add button and the folder the stations' folders go into (in the Located tab)."""
        gui = self.gui
        kinds = tuple(STATION_KINDS)
        self.w_station_kind = gui.add_dropdown("add a station", kinds, initial_value=kinds[0],
                                               hint=STATION_HINTS["kind"])
        self.w_add_station = gui.add_button("add the station", hint=STATION_HINTS["add"])
        self.container = gui.add_folder("further stations", expand_by_default=True)
        self.w_add_station.on_click(self._guarded(lambda _e: self.add(str(self.w_station_kind.value))))

    # ------------------------------------------------------------------ what the controls ask
    def stations(self) -> tuple:
        """The stations of the controls, in their order (``Rig.stations``)."""
        return tuple(e.station() for e in self.entries)

    def values(self) -> list[dict]:
        """Each station's JSON form, in order."""
        return [e.values() for e in self.entries]

    def set(self, values: list, notify: bool = False):
        """The stations ``values`` (JSON forms) in place of the present ones (a teacher's, a scenario's)."""
        with self._lock:
            if [dict(v) for v in values] == self.values():
                return
            for entry in list(self.entries):
                self._remove(entry, notify=False)
            for v in values:
                self.add(v["kind"], dict(v), notify=False)
        if notify:
            self._changed()

    def lock(self, locked: bool):
        """Every station's input locked (a follower's) or unlocked."""
        self.locked = locked
        self.w_add_station.disabled = self.w_station_kind.disabled = locked
        for entry in self.entries:
            for handle, _ in entry.sliders.values():
                handle.disabled = locked
            entry.remove_button.disabled = locked

    # ------------------------------------------------------------------ adding and removing
    def add(self, kind: str, values: dict | None = None, notify: bool = True) -> StationEntry:
        """A folder of sliders for a station of ``kind`` (its fields ``values`` [SI], else :func:`initial_station`)."""
        specs = station_sliders(kind, self._scale_rig())
        values = initial_station(kind, specs) if values is None else values
        gui = self.gui
        with self._lock:
            with self.container:
                folder = gui.add_folder(self._title(len(self.entries) + 1, kind), expand_by_default=True)
            entry = StationEntry(kind, folder)
            with folder:
                for name, spec in specs.items():
                    v = values.get(name)        # None (inf, an intact hinge) has no slider position: the middle
                    shown = 0.5 * (spec.low + spec.high) if v is None or math.isinf(v) else spec.shown(float(v))
                    # a value beyond the slider (a teacher's, a scenario's) widens it, never clamped silently
                    handle = gui.add_slider(spec.label, min=min(spec.low, shown), max=max(spec.high, shown),
                                            step=spec.step, initial_value=shown, disabled=self.locked,
                                            hint=self._hint(kind, name))
                    handle.on_update(self._guarded(lambda _e: self._changed()))
                    entry.sliders[name] = (handle, spec)
                entry.remove_button = gui.add_button("remove this station", disabled=self.locked,
                                                     hint=STATION_HINTS["remove"])
                entry.remove_button.on_click(self._guarded(lambda _e, entry=entry: self.remove(entry)))
            self.entries.append(entry)
        if notify:
            self._changed()
        return entry

    def remove(self, entry: StationEntry):
        self._remove(entry, notify=True)

    def _remove(self, entry: StationEntry, notify: bool):
        with self._lock:
            if entry not in self.entries:
                return
            self.entries.remove(entry)
            entry.folder.remove()
            for i, e in enumerate(self.entries, start=1):      # the folders named by their place in the list
                e.folder.label = self._title(i, e.kind)
        if notify:
            self._changed()

    @staticmethod
    def _title(i: int, kind: str) -> str:
        return f"stations[{i}]: {kind.replace('_', ' ')}"

    @staticmethod
    def _hint(kind: str, name: str) -> str:
        rule = STATION_KINDS[kind].rule(name)
        return f"{rule.meaning} [{rule.unit}] (solver/stations.py, {kind})"
