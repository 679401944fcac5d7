"""The lab's web server: one viser server, one Session per browser tab.

Binds 127.0.0.1 unless asked otherwise. viser silently moves to the next port when the
requested one is busy; the lab refuses instead, so that the printed URL is the served one.
"""

import errno
import functools
import secrets
import socket
import threading
import time
from pathlib import Path

import viser

from lab.compute.executor import Executor, LocalExecutor
from lab.lessons import DEFAULT_LESSON, all_lessons
from lab.spec.config import ConfigError
from lab.ui.classroom import Classroom
from lab.ui.console import TeacherConsole
from lab.ui.limits import Limits
from lab.ui.retention import MB, RunStore
from lab.ui.session import Session
from lab.ui.views import VIEWS, view_name
from lab.ui.wire import closed, guard_messages, quiet_loop_errors

GONE_KEPT_S = 600.0  # how long a tab that left before its session was made is remembered


class PortInUse(RuntimeError):
    pass


class BadAddress(ValueError):
    pass


def check_address(host: str, port: int) -> None:
    """Refuse a port out of range, an address that is not one of this machine's, and a port in use.

    The probe binds as the web server does (SO_REUSEADDR), so the sockets a stopped server leaves in
    TIME_WAIT do not count as "in use": a restart right after a stop works."""
    if not 1 <= port <= 65535:
        raise BadAddress(f"--port: must be in 1…65535 (got {port})")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as err:
        raise BadAddress(f"--host: {host!r} is not an address or a host name this machine knows "
                         f"({getattr(err, 'strerror', None) or err}); e.g. 127.0.0.1 or 0.0.0.0") from None
    family, _, _, _, sockaddr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(sockaddr)
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                raise PortInUse(f"port {port} on {host} is already in use ({err.strerror}); "
                                f"stop the other server or pass --port with a free port") from None
            raise BadAddress(f"--host: cannot serve on {host} port {port} ({err.strerror}); use an address of "
                             f"this machine, e.g. 127.0.0.1 or 0.0.0.0") from None


class LabApp:
    def __init__(self, host: str = "127.0.0.1", port: int = 8080, lesson: str = DEFAULT_LESSON,
                 runs_dir: Path = Path("runs"), animate: bool = True, limits: Limits = Limits(),
                 executor: Executor | None = None, teacher_port: int | None = None, submissions: Path | None = None):
        """teacher_port: also serve the teacher's console there (lab/ui/console.py), behind a token."""
        self.lessons = {lesson.id: lesson for lesson in all_lessons()}
        for item in self.lessons.values():  # a lesson naming a view the page lacks is refused before any tab opens
            name = view_name(item, item.experiment_config())
            if name not in VIEWS:
                raise ConfigError(f"{item.path.name}: view {name!r} is not a view of the page; allowed: "
                                  f"{', '.join(VIEWS)}")
        if lesson not in self.lessons:
            raise ValueError(f"unknown lesson {lesson!r}; known lessons: {', '.join(self.lessons)}")
        check_address(host, port)
        self.default_lesson, self.runs_dir, self.animate = lesson, Path(runs_dir), animate
        self.limits = limits
        self.submissions = Path(submissions) if submissions is not None else None
        if self.submissions is not None:
            self.submissions.mkdir(parents=True, exist_ok=True)
        self.store = RunStore(self.runs_dir, int(limits.session_disk_mb * MB), int(limits.disk_mb * MB))
        self.turned_away = 0  # tabs refused because the class was full (--max-sessions)
        self.classroom = Classroom()
        if teacher_port is not None:
            check_address(host, teacher_port)
        self.executor = executor or LocalExecutor(limits.workers)
        self.server = viser.ViserServer(host=host, port=port, label="Bellman Lab", verbose=False)
        if self.server.get_port() != port:
            served = self.server.get_port()
            self.server.stop()
            self.executor.close()
            raise PortInUse(f"port {port} became busy (viser moved to {served}); pass --port with a free port")
        self.host, self.port = host, port
        self.sessions: dict[int, Session] = {}
        self._gone: dict[int, float] = {}  # tabs whose disconnect ran before their session was in `sessions`
        self._opening = 0  # sessions being made (counted against --max-sessions)
        self._lock = threading.Lock()
        self.server.gui.configure_theme(titlebar_content=None, control_width="large", dark_mode=False)
        self.server.gui.main_panel.dock_right()  # the panel beside the scene, not over it: the camera frames what is visible
        guard_messages(self.server.gui)
        quiet_loop_errors(self.server._event_loop)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)
        self.console: TeacherConsole | None = None
        self.token: str | None = None
        if teacher_port is not None:
            self.token = secrets.token_urlsafe(12)
            try:
                self.console = TeacherConsole(self, host, teacher_port, self.token)
            except OSError:
                self.stop()
                raise

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def _connect(self, client) -> None:
        """viser runs a tab's connect and disconnect callbacks each on its own pool thread: a tab closed within a
        second of opening may be gone (its disconnect run) before its Session is made, or while it is, and viser
        may even register a tab whose connection has closed (no disconnect follows). The session of a tab that
        has gone is closed here, so that no session outlives its tab."""
        guard_messages(client.gui, functools.partial(self._tell, client.client_id))
        with self._lock:
            if self._gone.pop(client.client_id, None) is not None or closed(client):
                return
            full = len(self.sessions) + self._opening >= self.limits.max_sessions
            if full:
                self.turned_away += 1
            else:
                self._opening += 1
        if full:
            client.gui.add_markdown(f"**This lab is full**: it serves at most {self.limits.max_sessions} tabs at once "
                                    "(the teacher's --max-sessions). Close another tab of the lab, or ask the teacher; "
                                    "then reload this page.")
            return
        session = None
        try:
            session = Session(client, self.lessons, self.default_lesson, self.store, self.executor, self.animate,
                              self.limits, self.classroom, self.submissions)
        finally:
            with self._lock:
                self._opening -= 1
                gone = self._gone.pop(client.client_id, None) is not None or session is None or closed(client)
                if not gone:
                    self.sessions[client.client_id] = session
        if gone and session is not None:
            session.close()

    def _tell(self, client_id: int, text: str) -> None:
        with self._lock:
            session = self.sessions.get(client_id)
        if session is not None:
            session.told(text)

    def _disconnect(self, client) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
            if session is None:  # its connect has not run, or not to its end: it closes what it makes
                now = time.monotonic()
                self._gone = {c: t for c, t in self._gone.items() if now - t < GONE_KEPT_S}
                self._gone[client.client_id] = now
        if session is not None:
            session.close()

    def live_sessions(self) -> list[Session]:
        with self._lock:
            return list(self.sessions.values())

    def stop(self) -> None:
        if getattr(self, "console", None) is not None:
            self.console.stop()
        with self._lock:
            sessions, self.sessions = list(self.sessions.values()), {}
        for s in sessions:
            s.close()
        self.executor.close()
        self.server.stop()
