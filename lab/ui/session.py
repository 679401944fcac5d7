"""One learner's tab: its lesson, parameters, run, recording and views, driven by one owner thread.

viser callbacks never do work themselves: they `post` a function to the session's queue.
The owner thread applies posted changes (at once when no run started in the last 300 ms,
else 300 ms after the learner stops moving the control, so that a drag re-runs once),
and redraws about 20 times a second inside `client.atomic()`. Runs compute in the server's
worker processes (lab/compute/executor.py): the session submits a run, tells its worker how fast to go
(the speed, pause, step), and draws the iterates the worker streams back, which the executor's
reader thread posts to the queue like any other event.
"""

import html
import itertools
import math
import queue
import sys
import threading
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from viser import GuiFolderHandle

from lab.compute.executor import Batch, Executor, Failure, Finished, RunRequest
from lab.lessons import Lesson
from lab.runs.runner import default_out_dir
from lab.spec.config import ConfigError
from lab.spec.registry import GRID_BASES, estimate
from lab.systems import PLANTS
from lab.ui.assignment_work import AssignmentWork
from lab.ui.classroom import LESSON, Classroom, Preset
from lab.ui.framing import CameraFraming
from lab.ui.inputs import Guard
from lab.ui.limits import Limits
from lab.ui.narrative import to_html
from lab.ui.pacing import FRAME_S, Pacing
from lab.ui.panels import source as source_panel
from lab.ui.panels.assignment import AssignmentPanel, tasks_of
from lab.ui.panels.controls import ControlView, labelled
from lab.ui.panels.run import RunPanel
from lab.ui.readouts import run_rows
from lab.ui.remote_run import RemoteRun
from lab.ui.retention import RunStore
from lab.ui.run_plots import RunPlots
from lab.ui.views import ORDER, View, view_for

DEBOUNCE_S = 0.3
MAX_NAME = 40
_run_numbers = itertools.count(1)


def check_page_cap(lesson, config, limits: Limits = Limits()) -> None:
    """The page keeps runs live: the lesson and the server (--max-grid-points) may cap the basis grid below what
    `lab run` accepts."""
    n = int(np.prod(config.approximator.grid))
    cap = min(lesson.page_max_grid_points, limits.max_grid_points)
    if config.approximator.type in GRID_BASES and n > cap:
        whose = "this lesson's page" if cap == lesson.page_max_grid_points else "this server (--max-grid-points)"
        raise ConfigError(f"approximator.grid: {config.approximator.grid} has {n} points; {whose} allows at most "
                          f"{cap} (run larger grids with `lab run`)")


def merge_changes(lesson, overrides: dict, staged: dict, limits: Limits = Limits(),
                  locked: frozenset[str] = frozenset()):
    """Apply staged control values one by one on top of the accepted overrides.

    Each value must be one the lesson's control offers (its min/max, its options: checked here, at
    the server, whatever the widget sent), not of a control the teacher locked, and give a valid
    config. Returns (accepted overrides, config of the last good change or None, {key: error}); a
    bad value is skipped, so that it cannot swallow a good one staged in the same debounce window.
    """
    controls = {c.key: c for c in lesson.controls}
    accepted, config, errors = dict(overrides), None, {}
    for key, value in staged.items():
        try:
            if key not in controls:
                raise ConfigError(f"{key}: this lesson's page has no such control")
            if key in locked:
                raise ConfigError(f"{key}: locked by the teacher (the class works with the value the teacher set)")
            try:
                controls[key].check(value)
            except ValueError as err:
                raise ConfigError(f"{key}: {err}") from None
            candidate = lesson.experiment_config({**accepted, key: value})
            check_page_cap(lesson, candidate, limits)
        except ConfigError as err:
            errors[key] = str(err)
            continue
        accepted[key], config = value, candidate
    return accepted, config, errors


@dataclass
class Starting:
    """A run submitted and not answered yet, with what it will make the page's state once it starts."""

    run: RemoteRun
    accepted: dict  # the overrides it runs
    started_by: list[str] = field(default_factory=list)  # the controls whose change started it
    at: float = field(default_factory=time.monotonic)


def pinned_label(run, settings: dict) -> str:
    """What a pinned run was: its run number, its last iterate and the settings it ran with beyond the lesson's."""
    changed = ", ".join(f"{k} = {v}" for k, v in settings.items())
    return (f"run {run.recording.parent.name.rsplit('-', 1)[-1]}, iteration {run.last.k}, γ = {run.config.gamma:g}"
            + (f" ({changed})" if changed else ""))


class Session:
    def __init__(self, client, lessons: dict, lesson_id: str, store: RunStore, executor: Executor,
                 animate: bool = True, limits: Limits = Limits(), classroom: Classroom | None = None,
                 submissions: Path | None = None):
        """submissions: where *Submit* writes an assignment's settings (server.py --submissions); None: no Submit."""
        self.client = client
        self.submissions = submissions
        self.assignment: AssignmentPanel | None = None
        self.executor = executor
        self.classroom = classroom or Classroom()
        self.student_name = ""  # what the student typed for the teacher's console
        self.result: dict = {}  # the latest run in brief, for the teacher's console (replaced whole: read anywhere)
        self._setting_picker = False
        self.limits = limits
        self.compute_s = 0.0  # seconds the current run has computed (its steps), against limits.max_run_s
        self.started_by: list[str] = []  # the controls whose change started the current run
        self.lessons = lessons
        self.store = store
        self.runs_dir = store.session_dir(f"tab{client.client_id}")  # this tab's runs, under the disk budget
        self.animate_default = animate
        self.commands: queue.Queue[Callable[[], None]] = queue.Queue()
        self.closing = threading.Event()
        self.closed = threading.Event()
        self.run: RemoteRun | None = None  # the run the page shows
        self.pinned: RemoteRun | None = None  # the run the learner pinned to compare with (Pin this run)
        self.pinned_settings: dict = {}
        self.starting: Starting | None = None  # the run that will replace it once its first iterate comes
        self.runs_started = 0
        self.lesson: Lesson | None = None
        self.view: View | None = None
        self.controls: dict[str, ControlView] = {}
        self.overrides: dict = {}
        self.pending: dict = {}
        self.pending_at = 0.0
        self.pacing = Pacing()
        self.framing = CameraFraming(client)
        self.started_at = self.changed_at = 0.0
        self.frames = 0
        self.failures: set[str] = set()  # failures already logged: a repeated one is not logged again
        self.guard = Guard(lambda text: self.post(lambda: self._refuse_input(text)), f"tab {client.client_id}")
        self.thread = threading.Thread(target=self._loop, name=f"lab-session-{client.client_id}", daemon=True)
        preset = self.classroom.preset
        self.post(lambda: self._build(lesson_id if preset is None else preset.lesson,
                                      {} if preset is None else preset.overrides))
        self.thread.start()

    # -- called from viser's threads --------------------------------------------------
    def post(self, fn: Callable[[], None]) -> None:
        self.commands.put(fn)

    def close(self, timeout: float = 10.0) -> None:
        """Stop the owner thread; the runs of the tab are cancelled and finished into their folders."""
        self.closing.set()
        self.post(lambda: None)
        self.thread.join(timeout)

    # -- the owner thread ---------------------------------------------------------------
    def _loop(self) -> None:
        next_frame = time.monotonic()
        last_frame = next_frame
        try:
            while not self.closing.is_set():
                timeout = max(0.0, next_frame - time.monotonic()) if self._busy() else FRAME_S
                try:
                    self._guarded(self.commands.get(timeout=timeout))
                    while True:
                        self._guarded(self.commands.get_nowait())
                except queue.Empty:
                    pass
                if self.closing.is_set():
                    break
                self._guarded(self._apply_pending)
                now = time.monotonic()
                if now >= next_frame:
                    self._guarded(lambda: self._frame(now - last_frame))
                    last_frame, next_frame = now, now + FRAME_S
                self._guarded(self._pace)
        finally:
            runs = [r for r in (self.run, self.starting.run if self.starting else None) if r is not None]
            for run in runs:
                self._drop(run)
            for run in runs:  # the worker writes summary.json, params.npz and the recording
                if not run.handle.wait(30):
                    print(f"lab: tab {self.client.client_id}: the run in {run.out_dir} did not finish in 30 s",
                          file=sys.stderr)
            self.closed.set()

    def _drop(self, run: RemoteRun) -> None:
        """The tab no longer shows the run: cancelled in its worker (if still computing), then free for the budget."""
        run.handle.cancel()
        if run.unwanted():
            self._finished(run)

    def _finished(self, run: RemoteRun) -> None:  # the reader thread or the owner thread
        """A run's files are written and no tab shows it: it joins the disk budget (the tab may be gone)."""
        self.store.end(run.out_dir)
        self.enforce_budget()

    def enforce_budget(self) -> None:
        """Over the disk budget, the oldest recordings that are neither kept nor shown in a tab are deleted."""
        try:
            self.store.enforce()
        except OSError as err:
            print(f"lab: tab {self.client.client_id}: could not apply the disk budget: {err}", file=sys.stderr)

    def _keep(self, kept: bool) -> None:
        if self.run is not None and self.run.out_dir.exists():
            self.store.keep(self.run.out_dir, kept)

    def _guarded(self, fn: Callable[[], None]) -> None:
        """Run one piece of the session's work; a failure is reported in the page, the session lives on.
        A failure that repeats (a frame that fails 20 times a second) is logged and shown once."""
        try:
            fn()
        except Exception as err:
            if "on a removed" in str(err):
                return  # the tab closed mid-frame (viser removed its scene before telling the session): a no-op
            key = f"{type(err).__name__}: {err}"
            if key in self.failures:
                return
            self.failures.add(key)
            traceback.print_exc(file=sys.stderr)
            self.status.content = f"⚠ internal error: {html.escape(repr(err))} (details in the server's log)"

    def _refuse_input(self, text: str) -> None:
        """A value no widget of the page could have sent (a crafted message): refused and told to the tab (the
        log has its line already: lab/ui/log.py)."""
        self.status.content = f"⚠ {html.escape(text)}"

    def told(self, text: str) -> None:
        """A message of the tab's refused before any control saw it (lab/ui/wire.py)."""
        self.post(lambda: self._refuse_input(text))

    def _busy(self) -> bool:
        return self.starting is not None or (self.run is not None and self.pacing.playing and not self.run.stopped)

    # -- building the page ------------------------------------------------------------------
    def _build(self, lesson_id: str, overrides: dict) -> None:
        gui = self.client.gui
        self.client.camera.on_update(lambda _: self.post(lambda: self.framing.reported(self.view)))
        ids = list(self.lessons)
        self.picker = gui.add_dropdown("lesson", options=ids, initial_value=lesson_id, hint="pick a lesson")
        self.name_box = gui.add_text("your name", "", hint=f"shown to the teacher; up to {MAX_NAME} letters")
        tabs = gui.add_tab_group()
        self.lab_tab, self.text_tab = tabs.add_tab("Lab"), tabs.add_tab("Lesson")
        with self.text_tab:
            self.narrative = gui.add_html("")
            self.source_panel = gui.add_html("")
        with self.lab_tab:
            self.panel = RunPanel(gui, self.guard, self.post, {
                "play": lambda _: self._toggle_play(), "step": lambda _: self._step_once(),
                "reset": lambda _: self._restart(), "keep": lambda kept: self._keep(bool(kept)),
                "pin": lambda _: self._toggle_pin(), "speed": self._set_speed})
        self.speed_box, self.keep_box, self.status = self.panel.speed_box, self.panel.keep_box, self.panel.status
        self.readouts = self.panel.readouts
        self.params_folder: GuiFolderHandle | None = None  # made again for each lesson (_load)
        with self.lab_tab:
            self.plots = RunPlots(gui)
        guard = self.guard
        guard.on_update(self.picker, lambda e: None if self._setting_picker else self.post(lambda: self._pick(e.target.value)))
        guard.on_update(self.name_box, lambda e: self.post(lambda: self._set_name(e.target.value)))
        self._load(lesson_id, overrides)

    def _set_name(self, text: str) -> None:
        name = " ".join(text.split())
        if len(name) > MAX_NAME or not all(ch.isalnum() or ch in " .-_'" for ch in name):
            self.name_box.value = self.student_name
            self.status.content = (f"⚠ your name: at most {MAX_NAME} letters, digits, spaces or .-_' "
                                   f"(kept {self.student_name or 'none'!r})")
            return
        self.student_name = name
        self.status.content = ""

    def _pick(self, lesson_id: str) -> None:
        """The learner picked a lesson: loaded, unless the teacher locked the lesson."""
        if self.classroom.locks(self.lesson.id, LESSON):
            self._show_picker(self.lesson.id)
            self.status.content = "⚠ lesson: locked by the teacher (the class works on this lesson)"
            return
        self._load(lesson_id)

    def _show_picker(self, lesson_id: str) -> None:
        self._setting_picker = True
        try:
            self.picker.value = lesson_id
        finally:
            self._setting_picker = False

    def apply_preset(self, preset: Preset) -> None:
        """The teacher pushed a preset (posted to this tab's thread): its lesson with its parameters, its locks."""
        self._show_picker(preset.lesson)
        if self.lesson is None or self.lesson.id != preset.lesson:
            self._load(preset.lesson, preset.overrides)
            return
        self.pending = {}
        self.config = self.lesson.experiment_config(preset.overrides)
        for key, control in self.controls.items():
            control.set(self.value_of(key))
            control.show_error(None)
        self._apply_locks()
        self._start_run(self.config, dict(preset.overrides), [])

    def _apply_locks(self) -> None:
        lesson_locked = self.classroom.locks(self.lesson.id, LESSON)
        self.picker.disabled = lesson_locked
        for key, control in self.controls.items():
            control.lock(self.classroom.locks(self.lesson.id, key))

    def _restart(self) -> None:
        self._start_run(self.config, self.overrides)

    def _toggle_pin(self) -> None:
        """Pin the run on the page (or unpin the pinned one): its history and last iterate stay for comparison."""
        if self.pinned is not None:
            self.pinned = None
        elif self.run is not None and self.run.last is not None:
            self.pinned, self.pinned_settings = self.run, dict(self.overrides)
        self.panel.pin_button.label = "Unpin" if self.pinned is not None else "Pin this run"
        self.panel.pinned_text.content = "" if self.pinned is None else (
            f'<div id="pinned-run" style="font-size:12px">pinned: '
            f'{html.escape(pinned_label(self.pinned, self.pinned_settings))}</div>')
        self.plots.clear()  # redrawn with (or without) the pinned curves
        self.view.on_pinned(self.pinned)
        self.plots.draw(self.run, self.pinned)

    def _load(self, lesson_id: str, overrides: dict | None = None) -> None:
        """Show a lesson: its narrative, its controls, its view; start its run (the default, or with overrides)."""
        lesson = self.lessons[lesson_id]
        if self.pinned is not None:  # another lesson's run: nothing to compare with
            self._toggle_pin()
        for run in (self.run, self.starting.run if self.starting else None):  # another lesson's: not shown any more
            if run is not None:
                self._drop(run)
        self.run = self.starting = None
        if self.view is not None:
            self.view.remove()
        if self.params_folder is not None:  # a folder of its own per lesson: a reused one keeps the height
            self.params_folder.remove()  # its old content had (viser's collapse), hiding the new controls
        with self.lab_tab:
            self.params_folder = params_folder = self.client.gui.add_folder("Parameters", order=ORDER["Parameters"])
        self._clear_readouts()
        self.lesson, self.overrides, self.pending = lesson, dict(overrides or {}), {}
        self.config = lesson.experiment_config(self.overrides)
        self.narrative.content = (f'<div class="lab-narrative" style="font-size:13px;padding:0 6px;overflow-wrap:anywhere">'
                                  f'{to_html(lesson.narrative)}</div>')
        self.source_panel.content = source_panel.lesson_panel(lesson.source, self.config.model_dump(mode="json"))
        state_names = self._state_names()
        with params_folder:
            rewards = list(self._system().rewards)
            self.controls = {c.key: ControlView(self.client.gui, c, self.value_of(c.key), state_names, self._changed,
                                                self.guard,
                                                options=c.options or (rewards if c.key == "reward.type" else None))
                             for c in lesson.controls}
        self._apply_locks()
        if self.assignment is not None:
            self.assignment.remove()
            self.assignment = None
        tasks = tasks_of(lesson.id)
        if tasks:
            work = AssignmentWork(self)
            with self.lab_tab:
                self.assignment = work.panel = AssignmentPanel(
                    self.client.gui, tasks, self.submissions is not None, self.guard,
                    lambda a, t: self.post(lambda: work.check(a, t)), lambda a, t: self.post(lambda: work.submit(a, t)))
        with self.lab_tab:
            self.view = view_for(self, lesson, self.config)
        self.plots.show_for(self.config, self.view)
        self.framing.frame(self.view)
        self.speed_box.value = lesson.speed
        self._set_speed(lesson.speed)
        self.pacing.playing = True
        self.panel.show_playing(True)  # a new lesson plays, whatever the last one was left at
        self._start_run(self.config, dict(self.overrides))

    def _clear_readouts(self) -> None:
        """Nothing of the previous lesson's run stays on the page: its readouts, messages and curves."""
        self.readouts.clear()
        self.status.content = ""
        self.plots.clear()

    def _system(self):
        return PLANTS[self.config.system]

    def _state_names(self) -> tuple[str, ...]:
        return self._system().state_names

    def value_of(self, key: str):
        """The value of a dotted config key in the tab's config."""
        return self.config.value(key)

    def run_tag(self, kind: str = "") -> str:
        """The tag of a new run's folder of this tab: its client and a number of the server's ('-check-': a task's)."""
        return f"tab{self.client.client_id}-{next(_run_numbers)}" + (f"-{kind}-" if kind else "")

    @staticmethod
    def value_in(config, key: str):
        """The value of a dotted config key in `config`."""
        return config.value(key)

    # -- controls --------------------------------------------------------------------------
    def _changed(self, key: str, value) -> None:  # viser thread
        self.post(lambda: self._stage(key, value))

    def _stage(self, key: str, value) -> None:
        self.pending[key] = value
        self.pending_at = self.changed_at = time.monotonic()

    def _apply_pending(self) -> None:
        """Apply the staged changes: each valid one is kept, each bad one reported beside its control."""
        now = time.monotonic()
        if not self.pending or (now - self.pending_at < DEBOUNCE_S and now - self.started_at < DEBOUNCE_S):
            return
        staged, self.pending = self.pending, {}
        start = self.starting  # changes made while a run waits to start add to that run's
        base, started_by = (start.accepted, start.started_by) if start else (self.overrides, [])
        locked = frozenset(k for k in staged if self.classroom.locks(self.lesson.id, k))
        accepted, config, errors = merge_changes(self.lesson, base, staged, self.limits, locked)
        for key in staged:
            if key in errors:
                self._show_error(key, errors[key])
            elif key in self.controls:
                self.controls[key].show_error(None)
        if config is not None:
            self._start_run(config, accepted, started_by + [key for key in staged if key not in errors])

    def _show_error(self, key: str, message: str) -> None:
        """A bad value: say so beside its control, and put the control back to the value in use, so that the
        refused value is not sent again with the next change; the running run and its recording go on untouched."""
        control = self.controls.get(key)
        if control is not None:
            message = labelled(control.label, key, message)
            control.show_error(message + " — kept the previous value; the previous run goes on.")
            control.set(self.overrides.get(key, self.value_of(key)))
        self.status.content = f"⚠ {html.escape(message)}"

    # -- runs ------------------------------------------------------------------------------
    def _start_run(self, config, accepted: dict | None = None, started_by: list[str] | None = None) -> None:
        """Submit a new run. The run on the page goes on until the new one has made its first iterate; if the new
        one cannot start, the page says why and the old one stays. A start not answered yet is superseded."""
        if self.starting is not None:
            self._drop(self.starting.run)
            self.starting = None
        tag = self.run_tag()
        mode = self.pacing.mode
        request = RunRequest(self.lesson.id, config, default_out_dir(self.lesson.id, self.runs_dir, tag),
                             max_run_s=self.limits.max_run_s, every_iterate=self.view.every_iterate,
                             extras=self.view.extras, source=tuple(self.lesson.source),
                             credit=math.inf if mode == "max" else 0)
        run = RemoteRun(request, mode)
        self.store.begin(run.out_dir)

        def on_event(event) -> None:  # the executor's reader thread
            if isinstance(event, Finished):
                run.end(event.summary)  # here, not in the owner thread: a closed tab's runs end too
                if run.written():
                    self._finished(run)
            self.post(lambda: self._received(run, event))

        try:
            run.handle = self.executor.submit(request, on_event)
        except Exception as err:
            self.store.end(run.out_dir)
            self._refused(self._bug(err))
            return
        self.starting = Starting(run, dict(self.overrides if accepted is None else accepted), list(started_by or []))
        self.started_at = time.monotonic()

    def _received(self, run: RemoteRun, event) -> None:
        """What a worker sent about one of this tab's runs."""
        start = self.starting
        if start is not None and run is start.run:
            if isinstance(event, Batch):
                self._swap_in(start, event)
            elif isinstance(event, Failure):
                self.starting = None
                self._drop(run)
                self._start_failed(start, event)
            return
        if run is not self.run:
            return  # a superseded run finishing in its worker
        if isinstance(event, Batch):
            self._show(run, run.apply(event))
        elif isinstance(event, Failure):
            run.stopped = run.interrupted = True
            if event.during == "over_time":
                self._over_time(run, event.compute_s)
            else:
                self.status.content = f"⚠ the algorithm stopped: {html.escape(self._explain(event))}"
        elif isinstance(event, Finished):
            if event.error:
                self.status.content = f"⚠ {html.escape(event.error)}"
            self.plots.draw(self.run, self.pinned)
            self._readout()

    def _swap_in(self, start: Starting, first: Batch) -> None:
        """The new run has its first iterate: it replaces the one on the page (which is cancelled)."""
        run, old = start.run, self.run
        if old is not None:
            self._drop(old)
        self.starting = None
        self.run, self.config = run, run.config
        self.overrides, self.started_by = start.accepted, start.started_by
        self.keep_box.value = False  # a new run is not kept until the learner says so
        self.runs_started += 1
        self.pacing.credit = 0.0
        self.status.content = ""
        self.readouts.waiting.content = ""
        self.plots.show_for(run.config, self.view)
        iterates = run.apply(first)  # as a view always found it: the first iterate (and the extras) in
        self.view.on_run(run)
        self._show(run, iterates)
        self.plots.draw(self.run, self.pinned)
        self._readout()

    def _show(self, run: RemoteRun, iterates: list) -> None:
        """Draw a batch's iterates (run.apply has taken it in), then let the worker compute the next one."""
        for it in iterates:
            self.view.on_iterate(it)
        self.compute_s = run.compute_s
        run.handle.ack()

    def _start_failed(self, start: Starting, failure: Failure) -> None:
        """The run could not start: the reason in the page, beside the controls that asked for it."""
        self.readouts.waiting.content = ""
        reason = self._explain(failure)
        self._refused(reason)
        for key in start.started_by:
            if key not in self.controls:
                continue
            if failure.remedy in self.controls and key != failure.remedy:  # told beside the control that can avoid
                self.controls[key].set(self.overrides.get(key, self.value_of(key)))  # it only; this one put back
            else:
                self._show_error(key, f"{key}: {reason}")

    def _explain(self, failure: Failure) -> str:
        """A run's stop in words, shown beside the control that can avoid it when the page has it."""
        key = failure.remedy
        if key is not None and key in self.controls:
            self.controls[key].show_error(labelled(self.controls[key].label, key, failure.reason))
        return failure.reason

    def _bug(self, err: BaseException) -> str:
        """Not the learner's doing: a programming error, logged with its traceback; the session goes on."""
        traceback.print_exception(err, file=sys.stderr)
        return f"an internal error of the lab ({type(err).__name__}: {err}); the server's log has the details"

    def _refused(self, reason: str) -> str:
        keeps = " — the previous run goes on." if self.run is not None else ""
        self.status.content = f"⚠ could not start the run: {html.escape(reason)}{keeps}"
        return reason

    def _pace(self) -> None:
        self.pacing.pace(self.run)

    def _over_time(self, run: RemoteRun, compute_s: float) -> None:
        """The run has computed longer than the server allows: its worker stopped it, its recording is closed."""
        driver = estimate(run.config).time_driver
        message = (f"the run stopped after {compute_s:.0f} s of computing, this server's limit per run "
                   f"(--max-run-s {self.limits.max_run_s:g}); its recording is closed. To finish sooner, make "
                   f"smaller: {driver}")
        for key in self.started_by:
            if key in self.controls:
                self.controls[key].show_error(labelled(self.controls[key].label, key, message))
        self.status.content = f"⚠ {html.escape(message)}"

    def _step_once(self) -> None:
        self.pacing.step(self.run)
        self.panel.show_playing(False)

    def _toggle_play(self) -> None:
        self.pacing.playing = not self.pacing.playing
        self.panel.show_playing(self.pacing.playing)

    def _set_speed(self, value: str) -> None:
        self.pacing.set_speed(value)

    @property
    def playing(self) -> bool:
        """The run computes (at its speed); False: paused."""
        return self.pacing.playing

    # -- drawing -----------------------------------------------------------------------------
    def _frame(self, dt: float) -> None:
        if self._busy():
            self.pacing.earn(dt)
        self.frames += 1
        with self.client.atomic():
            self.view.frame(dt)
            self.plots.draw(self.run, self.pinned)
            self._readout()
            self.readouts.show_waiting(self.starting)

    def _where(self, run: RemoteRun) -> str:
        h = run.handle
        if h is None or run.summary is not None:
            return "–"
        shared = f", shared with {h.ahead} other run{'s' if h.ahead != 1 else ''}" if h.ahead else ""
        return f"worker {h.worker.index + 1} of {self.executor.size}{shared}"

    def _readout(self) -> None:
        run = self.run
        if run is None:
            return
        state, why = self._state(run)
        self.readouts.show(run, run_rows(run, state, why, self.view, "gamma" in self.overrides, self._where(run)),
                           self.lesson)
        self._publish(run, state)

    def _state(self, run: RemoteRun) -> tuple[str, str | None]:
        """The run's state in a word, and why it stopped (the summary's `stopped_by`, or the same rule applied to
        the last iterate until the summary arrives)."""
        if run.interrupted:
            return "stopped (error)", None
        if not run.stopped:
            return ("running" if self.pacing.playing else "paused"), None
        by = (run.summary or {}).get("stopped_by")
        state, why = ((by["state"], by["why"]) if by else run.exp.stop_reason(run.last, ended=run.converged)
                      if run.last is not None else (self.view.finished_word, None))
        return (state if self.view.finished_word == "converged" else self.view.finished_word), why

    def _publish(self, run: RemoteRun, state: str) -> None:
        """The latest run in brief, for the teacher's console."""
        s, ro = run.summary, run.rollout
        evaluation = s["evaluation"] if s else {}
        self.result = {
            "name": self.student_name or f"anonymous {self.client.client_id}",
            "lesson": run.lesson_id, "params": dict(self.overrides), "gamma": run.config.gamma, "state": state,
            "return": evaluation.get("return") if s else (ro.discounted_return if ro else None),
            "success": evaluation.get("success") if s else (ro.success if ro else None),
        }

