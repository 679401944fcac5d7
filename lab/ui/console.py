"""The teacher's console: a second web page, on its own port, that only the holder of the server's token opens.

`server.py --teacher` prints its address and token (the students' address never carries it). The console lists
the connected tabs (the name a student typed, else an anonymous label; the lesson; the latest result), pushes a
preset (a lesson and its parameters, validated as the students' pages validate a change) to every tab, locks
chosen controls, and plots the class's results: each student's return against γ, one point per student.
"""

import hmac
import html
import threading
import time

import numpy as np
import viser

from lab.charts.svg import Chart, Marker
from lab.common.text import cut
from lab.spec.config import ConfigError, parse_sets
from lab.ui.classroom import LESSON, Classroom
from lab.ui.log import refusals
from lab.ui.panels.controls import LABELS
from lab.ui.plots import WIDE_CHART, chart_panel
from lab.ui.wire import guard_messages, quiet_loop_errors

REFRESH_S = 1.0
WRONG_TOKEN_DELAY_S = 1.0  # each wrong token costs a second: guessing is slow


def validate_preset(lesson, text: str, limits) -> dict:
    """`key=value` pairs, one per line or separated by ';' → overrides the students' page would accept."""
    from lab.ui.session import merge_changes

    pairs = [p.strip() for line in text.replace(";", "\n").splitlines() if (p := line.strip())]
    overrides = parse_sets(pairs)
    accepted, _, errors = merge_changes(lesson, {}, overrides, limits)
    if errors:
        raise ConfigError("; ".join(errors.values()))
    return accepted


def fmt(v) -> str:
    return "–" if v is None else f"{v:.4g}" if isinstance(v, float) else html.escape(str(v))


class TeacherConsole:
    def __init__(self, app, host: str, port: int, token: str):
        self.app, self.token = app, token
        self.classroom: Classroom = app.classroom
        self.server = viser.ViserServer(host=host, port=port, label="Bellman Lab · teacher", verbose=False)
        if self.server.get_port() != port:
            served = self.server.get_port()
            self.server.stop()
            raise OSError(f"the teacher's port {port} is busy (viser moved to {served}); pass --teacher-port")
        self.host, self.port = host, port
        self.consoles: dict[int, dict] = {}  # client id → its widgets, once the token was given
        self.lock = threading.Lock()
        self.closing = threading.Event()
        self.server.gui.configure_theme(titlebar_content=None, control_width="large", dark_mode=False)
        self.server.gui.main_panel.dock_right()
        guard_messages(self.server.gui)
        quiet_loop_errors(self.server._event_loop)
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(lambda c: self._forget(c.client_id))
        self.thread = threading.Thread(target=self._refresh_loop, name="lab-teacher-console", daemon=True)
        self.thread.start()

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}"

    def _forget(self, client_id: int) -> None:
        with self.lock:
            self.consoles.pop(client_id, None)

    # -- the token ------------------------------------------------------------------------------
    def _connect(self, client) -> None:
        gui = client.gui
        guard_messages(gui)
        prompt = gui.add_markdown("**Teacher's console.** Type the token the server printed when it started.")
        box = gui.add_text("token", "", hint="printed by server.py --teacher")
        enter = gui.add_button("open the console")
        said = gui.add_markdown("")

        def tried(_) -> None:
            if hmac.compare_digest(box.value.strip().encode(), self.token.encode()):
                for h in (prompt, box, enter, said):
                    h.remove()
                self._build(client)
            else:
                time.sleep(WRONG_TOKEN_DELAY_S)
                said.content = "⚠ not the token this server printed"
                box.value = ""

        enter.on_click(tried)

    # -- the console ---------------------------------------------------------------------------
    def _build(self, client) -> None:
        gui = client.gui
        lessons = self.app.lessons
        w: dict = {"client": client}
        with chart_panel(gui).add_tab("The class"):  # what the console shows: wide, beside the controls
            w["table"] = gui.add_html("")
            w["plot"] = gui.add_html("")
        with gui.add_folder("Preset for every student"):
            first = self.classroom.preset.lesson if self.classroom.preset else self.app.default_lesson
            w["lesson"] = gui.add_dropdown("lesson", options=list(lessons), initial_value=first)
            w["params"] = gui.add_text("parameters", "", hint="key=value, separated by ';', e.g. gamma=0.9; "
                                       "approximator.grid=[21,11] (the lesson's controls only, in their page ranges)")
            w["lock_lesson"] = gui.add_checkbox("lock the lesson", False, hint="students cannot pick another lesson")
            w["locks_folder"] = gui.add_folder("lock these controls")
            w["locks"] = {}
            w["push"] = gui.add_button("push to every student")
            w["said"] = gui.add_markdown("")
        self._lock_boxes(w, first)
        w["lesson"].on_update(lambda e: self._lock_boxes(w, e.target.value))
        w["push"].on_click(lambda _: self._push(w))
        with self.lock:
            self.consoles[client.client_id] = w
        self._draw(w)

    def _lock_boxes(self, w: dict, lesson_id: str) -> None:
        for box in w["locks"].values():
            box.remove()
        with w["locks_folder"]:
            w["locks"] = {c.key: w["client"].gui.add_checkbox(c.label or LABELS.get(c.key, c.key), False,
                                                               hint=f"lock {c.key}")
                          for c in self.app.lessons[lesson_id].controls}

    def _push(self, w: dict) -> None:
        lesson = self.app.lessons[w["lesson"].value]
        try:
            overrides = validate_preset(lesson, w["params"].value, self.app.limits)
        except ConfigError as err:
            w["said"].content = f"⚠ not pushed: {html.escape(cut(str(err), 300))}"
            return
        except Exception as err:  # a bug of the lab's: said, logged in one line, the console goes on
            refusals.note("teacher's console", "preset", f"{type(err).__name__}: {cut(str(err), 120)}")
            w["said"].content = f"⚠ not pushed: the lab could not read it ({html.escape(type(err).__name__)})"
            return
        locked = {key for key, box in w["locks"].items() if box.value} | ({LESSON} if w["lock_lesson"].value else set())
        preset = self.classroom.push(lesson.id, overrides, frozenset(locked))
        sessions = self.app.live_sessions()
        for s in sessions:
            s.post(lambda s=s: s.apply_preset(preset))
        shown = ", ".join(f"{k}={v}" for k, v in overrides.items()) or "its defaults"
        w["said"].content = (f"preset {preset.number} pushed to {len(sessions)} tabs: {lesson.id} with "
                             f"{html.escape(shown)}; locked: {', '.join(sorted(locked)) or 'nothing'}")

    # -- the class, refreshed --------------------------------------------------------------------
    def _refresh_loop(self) -> None:
        while not self.closing.wait(REFRESH_S):
            with self.lock:
                consoles = list(self.consoles.values())
            for w in consoles:
                try:
                    self._draw(w)
                except Exception:  # a console closed meanwhile
                    pass

    def results(self) -> list[dict]:
        return [s.result for s in self.app.live_sessions() if s.result]

    def _draw(self, w: dict) -> None:
        results = self.results()
        rows = "".join(
            f"<tr><td>{html.escape(r['name'])}</td><td>{html.escape(r['lesson'])}</td>"
            f"<td>{html.escape(', '.join(f'{k}={v}' for k, v in r['params'].items()) or 'defaults')}</td>"
            f"<td>{fmt(r['gamma'])}</td><td>{fmt(r['return'])}</td>"
            f"<td>{'–' if r['success'] is None else 'yes' if r['success'] else 'no'}</td>"
            f"<td>{html.escape(r['state'])}</td></tr>" for r in results)
        table = (f'<table id="class-table" style="font-size:12px"><tr><th>student</th><th>lesson</th>'
                 f'<th>parameters</th><th>γ</th><th>return</th><th>success</th><th>state</th></tr>{rows}</table>'
                 f'<div style="font-size:12px">{len(results)} tab{"" if len(results) == 1 else "s"} connected</div>')
        if w["table"].content != table:
            w["table"].content = table
        plot = self.class_plot(results)
        if w["plot"].content != plot:
            w["plot"].content = plot

    def class_plot(self, results: list[dict]) -> str:
        """Each student's return against γ, one point per student, for the lesson most of the class is on."""
        lessons = [r["lesson"] for r in results]
        lesson = self.classroom.preset.lesson if self.classroom.preset else max(set(lessons), key=lessons.count,
                                                                                default="")
        points = [r for r in results if r["lesson"] == lesson and r["return"] is not None and np.isfinite(r["return"])]
        gammas = [r["gamma"] for r in points]
        span = max(gammas) - min(gammas) if gammas else 0.0
        xlim = ((max(0.0, min(gammas) - max(span * 0.1, 0.01)), min(1.0, max(gammas) + max(span * 0.1, 0.01)))
                if gammas else (0.0, 1.0))  # a discount is never above 1: the axis does not offer one
        chart = Chart(xlim=xlim, width=WIDE_CHART[0], height=WIDE_CHART[1], title=f"the class: return against γ ({lesson or 'no lesson yet'})", xlabel="γ",
                      ylabel="return", id="class-chart", empty_text="no student has a result yet",
                      markers=[Marker(r["gamma"], r["return"], "#c0392b" if r["success"] else "#3b6fd4",
                                      hover=f"{r['name']}: γ = {r['gamma']:g}, return {r['return']:.4g}")
                               for r in points])
        return chart.svg() + ('<div style="font-size:12px">red: the student\'s policy reached the goal; blue: not '
                              '(hover a point for the student)</div>')

    def stop(self) -> None:
        self.closing.set()
        self.thread.join(5)
        self.server.stop()
