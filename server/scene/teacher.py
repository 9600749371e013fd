"""Teacher mode: the browser that gave the teacher code leads; browsers that tick "follow" copy it.

:class:`TeacherHub` is the server's side (the code, who leads, what is shared with the followers);
:class:`TeacherControls` is one browser's side (lead, stop leading, follow, the badge, the class status).
"""
from __future__ import annotations

import hmac
import logging
import math
import threading
import time
from collections import OrderedDict, deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import viser

from .config import CAMERA_SHARE_HZ
from .hints import HINTS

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


#: the badge's icon: an inline SVG (a mortarboard), drawn without any emoji font (a box on a plain Linux)
BADGE_ICON = ('<svg width="22" height="16" viewBox="0 0 22 16" style="vertical-align:-2px" aria-hidden="true">'
              '<path d="M11 1 L21 6 L11 11 L1 6 Z" fill="#285aaa"/>'
              '<path d="M5 8 V12 C8 14.5 14 14.5 17 12 V8 L11 11 Z" fill="#285aaa"/></svg>')


def badge_text(following: bool, teacher_elsewhere: bool) -> str | None:
    """The badge above the controls of a following browser (None: no badge, HTML), waiting while no other
    browser leads. Its "explore on my own" switch is the button under it."""
    if not following:
        return None
    state = ("rig, play, pause and time are the teacher's; your controls are locked." if teacher_elsewhere
             else "(no teacher leads yet: waiting)")
    return (f'<div style="background:#e8f0fc;border-left:4px solid #285aaa;padding:4px 8px;font-size:14px">'
            f'{BADGE_ICON} <b>following the teacher</b><br>{state}</div>')


# ----------------------------------------------------------------------------- wrong codes, roles across a reload

#: wrong teacher codes one browser may give before it is locked out, and for how long [s]
CODE_TRIES = 5
CODE_LOCKOUT_S = 60.0
#: wrong codes are counted over this long [s] (ten minutes: a slow guesser is counted too)
CODE_WINDOW_S = 600.0
#: the browsers whose role the server remembers (a class of 30 reloading, with room)
ROLE_MEMORY = 500


@dataclass
class CodeAttempt:
    """A wrong teacher code: when (``time.time()``), from which browser (its key's first characters), locked out."""
    at: float
    browser: str
    locked: bool


class CodeGuard:
    """Wrong teacher codes per browser: :data:`CODE_TRIES` of them within :data:`CODE_WINDOW_S` lock that browser
    out for :data:`CODE_LOCKOUT_S` seconds (a code given meanwhile is not even compared); the attempts are kept for the
    teacher to see. ``clock`` is monotonic seconds (a test passes its own)."""

    def __init__(self, tries: int = CODE_TRIES, lockout_s: float = CODE_LOCKOUT_S, window_s: float = CODE_WINDOW_S,
                 clock=time.monotonic):
        self.tries, self.lockout_s, self.window_s, self.clock = tries, lockout_s, window_s, clock
        self._wrong: dict[str, list[float]] = {}
        self._locked_until: dict[str, float] = {}
        self.attempts: deque[CodeAttempt] = deque(maxlen=50)
        self._lock = threading.Lock()

    def locked_for(self, browser: str) -> float:
        """Seconds this browser is still locked out (0: it may try)."""
        with self._lock:
            return max(0.0, self._locked_until.get(browser, 0.0) - self.clock())

    def failed(self, browser: str) -> float:
        """A wrong code from ``browser``: the seconds it is now locked out (0 while it has tries left)."""
        now = self.clock()
        with self._lock:
            wrong = [t for t in self._wrong.get(browser, []) if now - t < self.window_s] + [now]
            locked = len(wrong) >= self.tries
            if locked:
                self._locked_until[browser] = now + self.lockout_s
                wrong = []
            self._wrong[browser] = wrong
            if len(self._wrong) > ROLE_MEMORY:
                self._wrong.pop(next(iter(self._wrong)))
            self.attempts.append(CodeAttempt(time.time(), browser[:6], locked))
            return self.lockout_s if locked else 0.0

    def succeeded(self, browser: str):
        with self._lock:
            self._wrong.pop(browser, None)

    def tries_left(self, browser: str) -> int:
        now = self.clock()
        with self._lock:
            return self.tries - len([t for t in self._wrong.get(browser, []) if now - t < self.window_s])


def attempts_text(attempts) -> str:
    """The teacher's line about the wrong codes given (none: empty)."""
    attempts = list(attempts)
    if not attempts:
        return ""
    last = attempts[-1]
    locked = sum(1 for a in attempts if a.locked)
    text = (f"Wrong teacher codes tried: **{len(attempts)}** (last at {time.strftime('%H:%M:%S', time.localtime(last.at))} "
            f"from browser {last.browser}")
    return text + (f"; {locked} lockout{'s' if locked != 1 else ''} of a minute)." if locked else ").")


@dataclass
class Role:
    """What the server remembers of a browser across a reload (under its key): teacher or follower, and the
    teacher's last settings and clock (restored with the lead)."""
    role: str | None = None                 # "teacher", "follower" or None
    follow_camera: bool = False
    controls: dict = field(default_factory=dict)
    playing: bool = True
    t: float = 0.0


class RoleBook:
    """Browser key -> :class:`Role`, the last :data:`ROLE_MEMORY` browsers."""

    def __init__(self, size: int = ROLE_MEMORY):
        self.size = size
        self._roles: OrderedDict[str, Role] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> Role:
        with self._lock:
            role = self._roles.get(key)
            if role is None:
                role = self._roles[key] = Role()
                while len(self._roles) > self.size:
                    self._roles.popitem(last=False)
            self._roles.move_to_end(key)
            return role


def restore_lead(role: Role, current_teacher_present: bool) -> bool:
    """A reloaded browser that led gets its lead back, unless another browser leads now (never a silent take-over)."""
    return role.role == "teacher" and not current_teacher_present

log = logging.getLogger("cablelink.scene")


def explorer_key(explorer) -> str:
    """The browser a code attempt or a role is counted for: its page's key, else its connection."""
    key = getattr(explorer, "browser_key", None)
    return key if key else f"connection-{getattr(getattr(explorer, 'client', None), 'client_id', id(explorer))}"


class TeacherHub:
    """The server's side of teacher mode (mixed into :class:`~cablelink.server.scene.hub.ExplorerServer`)."""

    def check_code(self, code: str) -> bool:
        """The teacher code, compared in constant time (a guessing browser learns nothing from timing)."""
        return hmac.compare_digest(str(code).strip().encode(), self.teacher_code.encode())

    def claim_teacher(self, explorer: "ClientExplorer", code: str) -> bool:
        """Lead the class with the teacher code; a wrong code is refused (and counted), a take-over announced.

        Never silent: the previous teacher is told that another browser took over, every follower that
        the class has a new teacher, and the new teacher whom it replaced. A browser locked out
        (:class:`CodeGuard`: five wrong codes, a minute) is refused without its code being compared; the
        teacher sees every wrong code (the Class tab and a notice).
        """
        browser = explorer_key(explorer)
        if self.code_guard.locked_for(browser) > 0:
            return False
        if not self.check_code(code):
            with self._lock:
                self.refused_codes += 1
            locked = self.code_guard.failed(browser)
            log.warning("a browser gave a wrong teacher code (refused; %d so far%s)", self.refused_codes,
                        "; locked out for a minute" if locked else "")
            self._tell_teacher_attempt(locked > 0)
            return False
        self.code_guard.succeeded(browser)
        self._install_teacher(explorer)
        return True

    def _tell_teacher_attempt(self, locked: bool):
        teacher = self.teacher
        if teacher is not None and not teacher.closed:
            teacher.notify("A wrong teacher code", "A browser gave a wrong teacher code" +
                           (" five times: it is locked out for a minute." if locked else "."), color="yellow")
        self._refresh_class_status()

    def resume_teacher(self, explorer: "ClientExplorer") -> bool:
        """A reloaded teacher's browser (its key led before) leads again, unless another browser leads now."""
        if not restore_lead(self.roles.get(explorer_key(explorer)), self.teacher is not None and
                            not self.teacher.closed):
            return False
        self._install_teacher(explorer)
        return True

    def remember_teacher(self, explorer: "ClientExplorer"):
        """The leaving teacher's settings and clock, kept under its key (a reload restores them with the lead)."""
        if explorer.browser_key is None:
            return
        role = self.roles.get(explorer.browser_key)
        role.controls, role.playing, role.t = explorer.control_values(), explorer.playing, explorer.t

    def _install_teacher(self, explorer: "ClientExplorer"):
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


class TeacherRole:
    """One browser's side of teacher mode: its role (leading, following), the teacher's settings it copied, its
    key (the role kept across a reload), and the badge and Class tab that show them."""

    def __init__(self, explorer: "ClientExplorer"):
        self.ex = explorer
        self.following = False
        self.leading = False
        self.browser_key: str | None = None   # this browser's key (its localStorage), given by the page script
        self.followed_values: dict = {}       # the teacher's settings last copied (a follower's change undone to them)

    # ------------------------------------------------------------------ the panel's handles, built in its order
    def is_following(self) -> bool:
        return self.following

    def followed(self) -> dict:
        """The teacher's settings last copied (a follower's own change is undone to them)."""
        return self.followed_values

    def build_badge(self, gui):
        """The badge of a following browser and its "explore on my own" switch (the panel's top)."""
        self.badge = gui.add_html("", visible=False)
        self.w_explore = gui.add_button("explore on my own", visible=False, color="blue",
                                        hint="Stop following the teacher: your controls are yours again.")
        self.w_explore.on_click(lambda _e: self._explore_alone())

    def build_class_tab(self, gui):
        H = HINTS
        self.w_code = gui.add_text("teacher code", "", hint=H["code"])
        self.w_lead = gui.add_button("lead the class", icon=viser.Icon.SCHOOL, hint=H["lead"])
        self.w_unlead = gui.add_button("stop leading", visible=False, hint=H["unlead"])
        self.w_follow = gui.add_checkbox("follow the teacher", False, hint=H["follow"])
        self.w_follow_camera = gui.add_checkbox("follow the teacher's camera too", False, hint=H["follow_camera"])
        self.class_md = gui.add_markdown("")
        self.attempts_md = gui.add_markdown("")
        self.w_lead.on_click(lambda _e: self._lead())
        self.w_unlead.on_click(lambda _e: self._unlead())
        self.w_follow.on_update(lambda _e: self._follow_changed())
        self.w_follow_camera.on_update(lambda _e: self._follow_changed())

    def build_key_box(self, gui):
        # the page script types this browser's key (its localStorage) here, and hides the box
        self.w_key = gui.add_text("browser key", "", hint="this browser's key (kept across a reload)")
        self.w_key.on_update(lambda _e: self._key_given())

    # ------------------------------------------------------------------ leading
    def _lead(self):
        ex = self.ex
        hub = ex.hub
        if hub is None:
            return
        if hub.claim_teacher(ex, self.w_code.value):
            return
        self.w_code.value = ""
        browser = explorer_key(ex)
        locked = hub.code_guard.locked_for(browser)
        if locked > 0:
            text = (f"**Locked out for {math.ceil(locked)} s**: five wrong teacher codes from this browser. "
                    "Wait a minute, then type the code `cablelink serve` printed.")
            self.class_md.content = text
            ex.notify("Locked out", f"Five wrong codes: try again in {math.ceil(locked)} s.", color="red")
            return
        left = hub.code_guard.tries_left(browser)
        self.class_md.content = (f"**Wrong teacher code: refused.** Leading the class needs the code `cablelink serve` "
                                 f"printed ({left} tr{'ies' if left != 1 else 'y'} left before a minute's lockout).")
        ex.notify("Wrong teacher code", "Refused: ask for the code printed by `cablelink serve`.", color="red")

    def _explore_alone(self):
        """The "explore on my own" switch: stop following (the controls are this browser's again)."""
        if self.following:
            self.w_follow.value = False         # its callback unlocks the controls

    def _key_given(self):
        """The page script gave this browser's key: its role before a reload comes back (the teacher's lead and
        settings, a follower's following)."""
        ex = self.ex
        key = str(self.w_key.value).strip()
        if not key or key == self.browser_key or len(key) > 64:
            return
        self.browser_key = key
        hub = ex.hub
        if hub is None:
            return
        role = hub.roles.get(key)
        if role.role == "teacher" and restore_lead(role, hub.teacher is not None and not hub.teacher.closed):
            if role.controls:
                ex.controls.set_controls(dict(role.controls))
                ex.clock.set_time(role.t)
                ex.clock.set_playing(role.playing)
            hub.resume_teacher(ex)
            ex.notify("You lead the class again", "Restored after the reload: your rig, time and followers.",
                      color="green")
        elif role.role == "follower" and not self.following:
            self.w_follow_camera.value = role.follow_camera
            self.w_follow.value = True

    def _remember_role(self):
        hub = self.ex.hub
        if hub is None or self.browser_key is None:
            return
        role = hub.roles.get(self.browser_key)
        role.role = "teacher" if self.leading else ("follower" if self.following else None)
        role.follow_camera = bool(self.w_follow_camera.value)

    def _unlead(self):
        self.leading = False
        self.w_unlead.visible = False
        self.w_lead.visible = True
        self._remember_role()
        if self.ex.hub is not None:
            self.ex.hub.release_teacher(self.ex)

    def got_lead(self, took_over: bool):
        self.leading = True
        self.w_code.value = ""
        self.w_lead.visible, self.w_unlead.visible = False, True
        if self.following:
            self.w_follow.value = False
        self._remember_role()
        self.ex.notify("You lead the class", "You took over from the previous teacher." if took_over
                       else "Followers now get your rig, play, pause and time.", color="green")

    def lost_lead(self):
        self.leading = False
        self.w_lead.visible, self.w_unlead.visible = True, False
        self._remember_role()
        self.ex.notify("Another browser took over", "Someone gave the teacher code and now leads the class.",
                       color="red")

    def refresh_class_status(self):
        ex = self.ex
        hub = ex.hub
        if hub is None:
            return
        teacher = hub.teacher
        followers = sum(1 for e in list(hub.clients.values()) if getattr(e, "following", False))
        text = class_status_text(teacher is ex, teacher is not None, followers)
        ex.send(self.class_md, "content", text)
        ex.send(self.attempts_md, "content", attempts_text(hub.code_guard.attempts) if teacher is ex else "")
        self._update_badge()

    def _update_badge(self):
        ex = self.ex
        hub = ex.hub
        teacher = hub.teacher if hub is not None else None
        text = badge_text(self.following, teacher is not None and teacher is not ex)
        if text is not None:
            ex.send(self.badge, "content", text)
        ex.send(self.badge, "visible", text is not None)
        ex.send(self.w_explore, "visible", text is not None)

    # ------------------------------------------------------------------ following
    def _follow_changed(self):
        ex = self.ex
        controls = ex.controls
        self.following = bool(self.w_follow.value)
        if self.following:
            self.followed_values = controls.values()
        controls.lock_for_follower(self.following)
        ex.tap.lock(self.following)
        self._remember_role()
        hub = ex.hub
        if self.following and self.leading:
            self._unlead()
        if self.following and hub is not None and hub.teacher is not None and hub.teacher is not ex:
            teacher = hub.teacher
            self.apply_controls(teacher.control_values())
            ex.clock.follow_clock(teacher.playing, teacher.t)
            if self.w_follow_camera.value:
                hub._last_camera_share = 0.0
                hub.share_camera(teacher)
        self._update_badge()
        if hub is not None:
            hub._refresh_class_status()

    def apply_controls(self, values: dict):
        """Take the teacher's settings: set every control, then recompute once."""
        if not self.following or self.ex.closed:
            return
        self.followed_values = dict(values)
        self.ex.tap.take_teachers(values.get("tap"))      # before the recompute that computes its run
        self.ex.controls.set_controls(values)
