"""Teacher mode: the browser that gave the teacher code leads; browsers that tick "follow" copy it.

:class:`TeacherHub` is the server's side (the code, who leads, what is shared with the followers);
:class:`TeacherControls` is one browser's side (lead, stop leading, follow, the badge, the class status).
"""
from __future__ import annotations

import hmac
import logging
import time
from typing import TYPE_CHECKING

from .config import CAMERA_SHARE_HZ

if TYPE_CHECKING:
    from .explorer import ClientExplorer


def lead_announcement(took_over: bool) -> tuple[str, str]:
    """(title, text) told to every follower when a browser starts leading (``took_over``: from another teacher)."""
    if took_over:
        return "New teacher", "Another browser took over as the teacher: you now follow it."
    return "The teacher leads", "The teacher leads the class: you follow its rig, play, time."


def followers_of(explorers, teacher, current_teacher) -> list:
    """The explorers that copy ``teacher``: none unless it is the ``current_teacher``; else the open ones that
    follow, the teacher itself excepted."""
    if teacher is None or current_teacher is not teacher:
        return []
    return [e for e in explorers if e is not teacher and e.following and not e.closed]


def class_status_text(leads: bool, teacher_present: bool, followers: int) -> str:
    """The Class tab's line: this browser ``leads``, another one does (``teacher_present``), or none."""
    if leads:
        return f"**You lead the class** ({followers} following)."
    if not teacher_present:
        return "No teacher leads the class now."
    return f"A teacher leads the class ({followers} following)."


def badge_text(following: bool, teacher_elsewhere: bool) -> str | None:
    """The badge above the controls of a following browser (None: no badge), waiting while no other browser leads."""
    if not following:
        return None
    if teacher_elsewhere:
        return ("### 🎓 following the teacher\nrig, play, pause and time are the teacher's; untick *follow* "
                "(Class tab) to explore alone.")
    return "### 🎓 following the teacher\n(no teacher leads yet: waiting)"

log = logging.getLogger("cablelink.scene")


class TeacherHub:
    """The server's side of teacher mode (mixed into :class:`~cablelink.server.scene.hub.ExplorerServer`)."""

    def check_code(self, code: str) -> bool:
        """The teacher code, compared in constant time (a guessing browser learns nothing from timing)."""
        return hmac.compare_digest(str(code).strip().encode(), self.teacher_code.encode())

    def claim_teacher(self, explorer: "ClientExplorer", code: str) -> bool:
        """Lead the class with the teacher code; a wrong code is refused (and counted), a take-over announced.

        Never silent: the previous teacher is told that another browser took over, every follower that
        the class has a new teacher, and the new teacher whom it replaced.
        """
        if not self.check_code(code):
            with self._lock:
                self.refused_codes += 1
            log.warning("a browser gave a wrong teacher code (refused; %d so far)", self.refused_codes)
            return False
        with self._lock:
            previous, self.teacher = self.teacher, explorer
        took_over = previous is not None and previous is not explorer and not previous.closed
        if took_over:
            previous.lost_lead()
        if previous is not explorer:
            self._tell_followers(*lead_announcement(took_over))
        explorer.got_lead(took_over)
        self.share(explorer)
        self.share_clock(explorer)
        self._refresh_class_status()
        return True

    def release_teacher(self, explorer: "ClientExplorer"):
        with self._lock:
            was = self.teacher is explorer
            if was:
                self.teacher = None
        if was:
            self._tell_followers("The teacher stopped leading", "You keep the last settings; untick follow to explore.")
            self._refresh_class_status()

    def _followers(self, teacher) -> list:
        with self._lock:
            return followers_of(self.clients.values(), teacher, self.teacher)

    def _tell_followers(self, title: str, body: str):
        with self._lock:
            followers = [e for e in self.clients.values() if getattr(e, "following", False) and not e.closed]
        for f in followers:
            f.notify(title, body)
        self._refresh_class_status()

    def _refresh_class_status(self):
        with self._lock:
            explorers = list(self.clients.values())
        for e in explorers:
            refresh = getattr(e, "refresh_class_status", None)
            if refresh is not None and not e.closed:
                try:
                    refresh()
                except Exception:
                    log.debug("class status not sent", exc_info=True)

    def share(self, teacher: "ClientExplorer"):
        """Copy the teacher's controls to the followers (in a small pool: the teacher's callback returns at once)."""
        followers = self._followers(teacher)
        if not followers:
            return
        values = teacher.control_values()
        for f in followers:
            self._share_pool.submit(f.apply_controls, values)

    def share_clock(self, teacher: "ClientExplorer"):
        """The teacher's play/pause and time to the followers (after a play, pause, step or scrub)."""
        for f in self._followers(teacher):
            f.follow_clock(teacher.playing, teacher.t)

    def share_camera(self, teacher: "ClientExplorer"):
        """The teacher's camera to the followers that asked for it (at most :data:`CAMERA_SHARE_HZ`)."""
        now = time.perf_counter()
        if now - self._last_camera_share < 1.0 / CAMERA_SHARE_HZ:
            return
        self._last_camera_share = now
        cam = teacher.client.camera
        try:
            pose = (tuple(cam.position), tuple(cam.look_at), tuple(cam.up_direction))
        except AssertionError:              # no camera message from the teacher yet
            return
        for f in self._followers(teacher):
            if f.w_follow_camera.value:
                self._share_pool.submit(f.set_camera, *pose)


class TeacherControls:
    """One browser's side of teacher mode (mixed into :class:`~cablelink.server.scene.explorer.ClientExplorer`)."""

    def notify(self, title: str, body: str, color: str = "blue"):
        try:
            self.client.add_notification(title, body, auto_close_seconds=8.0, color=color)
        except Exception:
            log.debug("notification not sent", exc_info=True)

    def _lead(self):
        hub = self.hub
        if hub is None:
            return
        if hub.claim_teacher(self, self.w_code.value):
            return
        self.w_code.value = ""
        self.class_md.content = "**Wrong teacher code: refused.** Leading the class needs the code `cablelink serve` printed."
        self.notify("Wrong teacher code", "Refused: ask for the code printed by `cablelink serve`.", color="red")

    def _unlead(self):
        self.leading = False
        self.w_unlead.visible = False
        self.w_lead.visible = True
        if self.hub is not None:
            self.hub.release_teacher(self)

    def got_lead(self, took_over: bool):
        self.leading = True
        self.w_code.value = ""
        self.w_lead.visible, self.w_unlead.visible = False, True
        if self.following:
            self.w_follow.value = False
        self.notify("You lead the class", "You took over from the previous teacher." if took_over
                    else "Followers now get your rig, play, pause and time.", color="green")

    def lost_lead(self):
        self.leading = False
        self.w_lead.visible, self.w_unlead.visible = True, False
        self.notify("Another browser took over", "Someone gave the teacher code and now leads the class.", color="red")

    def refresh_class_status(self):
        hub = self.hub
        if hub is None:
            return
        teacher = hub.teacher
        followers = sum(1 for e in list(hub.clients.values()) if getattr(e, "following", False))
        text = class_status_text(teacher is self, teacher is not None, followers)
        self._send(self.class_md, "content", text)
        self._update_badge()

    def _update_badge(self):
        hub = self.hub
        teacher = hub.teacher if hub is not None else None
        text = badge_text(self.following, teacher is not None and teacher is not self)
        if text is not None:
            self._send(self.badge, "content", text)
            self._send(self.badge, "visible", True)
        else:
            self._send(self.badge, "visible", False)

    def _follow_changed(self):
        self.following = bool(self.w_follow.value)
        for name in self.SHARED:
            getattr(self, name).disabled = self.following
        self.w_khub.disabled = self.following or bool(self.w_clamped.value)
        hub = self.hub
        if self.following and self.leading:
            self._unlead()
        if self.following and hub is not None and hub.teacher is not None and hub.teacher is not self:
            teacher = hub.teacher
            self.apply_controls(teacher.control_values())
            self.follow_clock(teacher.playing, teacher.t)
            if self.w_follow_camera.value:
                hub._last_camera_share = 0.0
                hub.share_camera(teacher)
        self._update_badge()
        if hub is not None:
            hub._refresh_class_status()

    def _share_if_teacher(self):
        if self.hub is not None and self.hub.teacher is self:
            self.hub.share(self)
