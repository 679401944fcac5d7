"""The lab's web server: one viser server, one Session per browser tab.

Binds 127.0.0.1 unless asked otherwise. viser silently moves to the next port when the
requested one is busy; the lab refuses instead, so that the printed URL is the served one.
"""

import socket
import threading
from pathlib import Path

import viser

from lab.lessons import all_lessons
from lab.ui.session import Session

DEFAULT_LESSON = "pendulum-fuzzy-q-iteration"


class PortInUse(RuntimeError):
    pass


def check_port_free(host: str, port: int) -> None:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as err:
            raise PortInUse(f"port {port} on {host} is already in use ({err.strerror}); "
                            f"stop the other server or pass --port with a free port") from None


class LabApp:
    def __init__(self, host: str = "127.0.0.1", port: int = 8080, lesson: str = DEFAULT_LESSON,
                 runs_dir: Path = Path("runs"), animate: bool = True):
        self.lessons = {lesson.id: lesson for lesson in all_lessons()}
        if lesson not in self.lessons:
            raise ValueError(f"unknown lesson {lesson!r}; known lessons: {', '.join(self.lessons)}")
        check_port_free(host, port)
        self.default_lesson, self.runs_dir, self.animate = lesson, Path(runs_dir), animate
        self.server = viser.ViserServer(host=host, port=port, label="Bellman Lab", verbose=False)
        if self.server.get_port() != port:
            served = self.server.get_port()
            self.server.stop()
            raise PortInUse(f"port {port} became busy (viser moved to {served}); pass --port with a free port")
        self.host, self.port = host, port
        self.sessions: dict[int, Session] = {}
        self._lock = threading.Lock()
        self.server.gui.configure_theme(titlebar_content=None, control_width="large", dark_mode=False)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def _connect(self, client) -> None:
        session = Session(client, self.lessons, self.default_lesson, self.runs_dir, self.animate)
        with self._lock:
            self.sessions[client.client_id] = session

    def _disconnect(self, client) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
        if session is not None:
            session.close()

    def stop(self) -> None:
        with self._lock:
            sessions, self.sessions = list(self.sessions.values()), {}
        for s in sessions:
            s.close()
        self.server.stop()
