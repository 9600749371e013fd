"""The Located tab's further stations (issue 22 item 3): any number of located effects beyond the first point
mass and hinge, each a folder of sliders from its kind's rules.

An "add a station" dropdown of the kinds (:data:`cablelink.solver.stations.STATION_KINDS`) and its button add a
folder per station with a slider per field (:func:`~.sliders.station_sliders`, from
:func:`cablelink.solver.stations.slider_descriptions`: the range in units of the field's scale, worked out for
the scenario's rig) and a remove button; the rig the controls describe carries them as ``Rig.stations``
(:func:`~.controls.rig_from_values`). A typed value beyond a station's slider grows the slider or, beyond what
its field's rule takes (:func:`~.sliders.station_typed_limits`), is refused with that range, as the rig's own
sliders do (:func:`~.messages.range_for`); a scenario's stations replace the ones added, said in the part's note
(:func:`scenario_notice`). The part owns its entries, handles and note; what it needs of the explorer is passed
in: the callback after a change, the guard that undoes a follower's own change, the rig that scales the
sliders, the notification.
"""
from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from cablelink.solver.stations import STATION_KINDS, StationKind, station_from_dict

from .messages import range_for
from .sliders import NUMBER_BOX_DIGITS, SliderSpec, station_sliders, station_typed_limits

__all__ = ["StationEntry", "StationControls", "initial_station", "scenario_notice"]

#: the hover explanations of the part's controls
STATION_HINTS = {
    "kind": "The kind of located effect the button adds: a point mass with its rotary inertia, a rotational hinge, "
            "a transverse spring to the ground, a band of other EI and rho (solver/stations.py).",
    "add": "Add a station of the kind chosen above: a folder of its sliders appears below (any number of them).",
    "remove": "Remove this station from the link.",
}


def _listed(values: list) -> str:
    return ", ".join(f"stations[{i}] {v['kind'].replace('_', ' ')}" for i, v in enumerate(values, start=1))


def scenario_notice(scenario: str, before: list, brought: list, flat_off: tuple = ()) -> str:
    """What the Located tab says when the scenario ``scenario`` replaced the located effects (pure).

    A scenario is a whole rig: it brings its own further stations ``brought`` (JSON forms; none when it declares
    none) in place of those the controls had, ``before``, and unticks the first point mass or hinge it lacks
    (``flat_off``: their names, when they were ticked). "" when nothing the controls had is gone or replaced."""
    if before == brought and not flat_off:
        return ""
    said = []
    added = "the one added" if len(before) == 1 else f"the {len(before)} added"
    if before and not brought:
        said.append(f"it declares no further station, so {added} ({_listed(before)}) "
                    f"{'was' if len(before) == 1 else 'were'} removed")
    elif brought:
        said.append(f"it brings its own {len(brought)} further station{'s' if len(brought) > 1 else ''} "
                    f"({_listed(brought)})" + (f" in place of {added}" if before else ""))
    if flat_off:
        said.append(f"it has no {' and no '.join(flat_off)}, so {'their boxes are' if len(flat_off) > 1 else 'its box is'} "
                    "unticked (the sliders keep their values)")
    again = f' Add {"it" if len(before) == 1 else "them"} again with "add the station".' if before else ""
    return f"**Scenario {scenario}**: " + "; ".join(said) + "." + again


def initial_station(kind: str, sliders: dict[str, SliderSpec]) -> dict:
    """A new station's fields [SI]: each slider at the middle of its range (a point station at half the link)."""
    return {"kind": kind, **{name: spec.value(0.5 * (spec.low + spec.high)) for name, spec in sliders.items()}}


@dataclass
class StationEntry:
    """One station's folder: its ``kind``, its sliders (field -> (handle, spec)), its remove button, each
    slider's last value taken (``last_good``, as shown: a refused typed value is set back to it)."""

    kind: str
    folder: object
    sliders: dict = field(default_factory=dict)
    remove_button: object = None
    last_good: dict = field(default_factory=dict)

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

    def __init__(self, gui, *, changed: Callable[[], None], guarded: Callable, scale_rig: Callable,
                 notify: Callable = lambda title, body, color="blue": None):
        self.gui = gui
        self._changed = changed          # after a change of the stations: the explorer recomputes
        self._guarded = guarded          # a follower's own change undone (Controls.guarded)
        self._scale_rig = scale_rig      # the rig whose L, rho, EI scale the sliders (the scenario's)
        self._notify = notify            # a notification in the browser (ClientExplorer.notify)
        self._lock = threading.RLock()    # one folder built at a time (viser's container context is one slot)
        self._restoring = False          # a refused value being set back: its own update is not a change
        self.entries: list[StationEntry] = []
        self.locked = False

    def build(self):
        """The dropdown, the add button and the folder the stations' folders go into (in the Located tab)."""
        gui = self.gui
        kinds = tuple(STATION_KINDS)
        self.w_station_kind = gui.add_dropdown("add a station", kinds, initial_value=kinds[0],
                                               hint=STATION_HINTS["kind"])
        self.w_add_station = gui.add_button("add the station", hint=STATION_HINTS["add"])
        self.note = gui.add_markdown("")        # a refused value, what a scenario did to the stations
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

    def take_scenario(self, scenario: str, values: list, flat_off: tuple = ()) -> str:
        """A scenario's stations ``values`` in place of the present ones (:meth:`set`), and what that did said in
        the note (:func:`scenario_notice`, returned; "" when nothing was replaced)."""
        before = self.values()
        self.set(values)
        notice = scenario_notice(scenario, before, [dict(v) for v in values], flat_off)
        self.say(notice)
        return notice

    def say(self, text: str):
        """``text`` in the part's note (a refusal, a scenario's change; "" clears it)."""
        if self.note.content != text:
            self.note.content = text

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
                    handle.precision = NUMBER_BOX_DIGITS
                    handle.on_update(self._guarded(lambda _e, entry=entry, name=name: self._typed(entry, name)))
                    entry.sliders[name] = (handle, spec)
                    entry.last_good[name] = shown
                entry.remove_button = gui.add_button("remove this station", disabled=self.locked,
                                                     hint=STATION_HINTS["remove"])
                entry.remove_button.on_click(self._guarded(lambda _e, entry=entry: self.remove(entry)))
            self.entries.append(entry)
        if notify:
            self.say("")
            self._changed()
        return entry

    def remove(self, entry: StationEntry):
        self.say("")
        self._remove(entry, notify=True)

    def _typed(self, entry: StationEntry, name: str):
        """A station's slider changed: a value beyond its range grows the range (to a round number) or, beyond
        what its field takes (:func:`~.sliders.station_typed_limits`), is refused with that range (the last
        value back, said in the note and a notification); never clamped silently. As the rig's own sliders
        (:meth:`~.controls.Controls._ranged_changed`)."""
        if self._restoring:
            return
        handle, _ = entry.sliders[name]
        with self._lock:
            place = self.entries.index(entry) + 1 if entry in self.entries else 0
        label = f"stations[{place}].{handle.label}"
        limits = station_typed_limits(entry.kind, name, self._scale_rig())
        decision = range_for(label, float(handle.value), float(handle.min), float(handle.max), limits)
        if not decision.take:
            self._restoring = True
            try:
                handle.value = entry.last_good[name]
            finally:
                self._restoring = False
            self.say(decision.message)
            self._notify("Value refused", decision.message.replace("**", ""), color="red")
            return
        if (decision.lo, decision.hi) != (handle.min, handle.max):
            handle.min, handle.max = decision.lo, decision.hi
        entry.last_good[name] = float(handle.value)
        self.say("")
        self._changed()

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
