"""What the explorer's parts share: the per-browser record of what was sent to each viser handle, and the flat
names under which the explorer shows its parts' state.
"""
from __future__ import annotations


class Sender:
    """Assign a viser handle's attribute only when it differs from what was sent last (viser resends on every set).

    One per browser, shared by its parts: ``send(handle, "content", text)``.
    """

    def __init__(self):
        self._sent: dict = {}

    def __call__(self, handle, attr: str, value) -> None:
        if self.changed(handle, attr, value):
            setattr(handle, attr, value)

    def changed(self, handle, attr: str, value) -> bool:
        """Whether ``value`` differs from what was sent last as ``handle.attr``; it is remembered as sent."""
        key = (id(handle), attr)
        if self._sent.get(key) == value:
            return False
        self._sent[key] = value
        return True

    def remember(self, handle, attr: str, value) -> None:
        """``value`` is what ``handle.attr`` holds now (created with it): not sent again."""
        self._sent[(id(handle), attr)] = value


class PartView:
    """The explorer's flat name for one of its parts' attributes (``explorer.t`` is ``explorer.clock.t``).

    The hub, the tests and the pages read an explorer by these names; the state itself is the part's.
    """

    def __init__(self, part: str, name: str | None = None):
        self.part, self.name = part, name

    def __set_name__(self, owner, name: str):
        if self.name is None:
            self.name = name

    def __get__(self, explorer, owner=None):
        if explorer is None:
            return self
        return getattr(getattr(explorer, self.part), self.name)

    def __set__(self, explorer, value):
        setattr(getattr(explorer, self.part), self.name, value)
