"""The class server attacked from the network, for real (lab/ui/app.py, wire.py, log.py): ghost tabs, uploads
aimed at a slider, values that break viser's casts, and a scene drawn after its tab closed. The server stays up,
gives back what each tab took, answers the next real tabs, and logs each kind of refusal in one short line."""

import asyncio
import time

import msgspec
import numpy as np
import pytest
import viser
import websockets
from browser import free_port, wait_until
from student import Student
from test_server_robustness import rss_mib, threads

from lab.ui.app import LabApp

pytestmark = pytest.mark.slow

CAMERA = {"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.0, -3.0, 2.0], "fov": 1.0,
          "near": 0.01, "far": 100.0, "image_height": 900, "image_width": 1400, "look_at": [0.0, 0.0, 0.0],
          "up_direction": [0.0, 0.0, 1.0]}


@pytest.fixture
def app(tmp_path):
    lab = LabApp(port=free_port(), runs_dir=tmp_path / "runs", animate=True)
    yield lab
    lab.stop()


async def _brief_tabs(url: str, n: int, abort: bool) -> None:
    """`n` tabs that open (the camera message makes viser count them connected) and leave at once: half close the
    websocket, half drop the connection mid-stream."""
    for i in range(n):
        ws = await websockets.connect(url.replace("http://", "ws://"), subprotocols=[f"viser-v{viser.__version__}"],
                                      max_size=None, close_timeout=1)
        await ws.send(msgspec.msgpack.encode(CAMERA))
        await asyncio.sleep(0.002 * (i % 7))  # a spread of moments within the session's construction
        if abort:
            ws.transport.abort()
        else:
            await ws.close()


def _cpu_s() -> float:
    with open("/proc/self/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    import os
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _brief_round(app) -> None:
    asyncio.run(_brief_tabs(app.url, 50, abort=False))
    asyncio.run(_brief_tabs(app.url, 50, abort=True))
    wait_until(lambda: not app.sessions and not app._opening, timeout=120, what="every brief tab's session closed")
    time.sleep(2.0)  # callbacks still queued on viser's pool
    assert not app.sessions, "no session outlives its tab"


def test_brief_tabs_leave_no_ghost_sessions_and_the_class_gets_in(app):
    _brief_round(app)
    before = threads()  # viser's callback pool has grown to what such a burst takes (at most 32 threads)
    _brief_round(app)
    # a second burst takes no more threads (on a loaded machine its last ones may take some seconds to end)
    wait_until(lambda: threads() <= before + 2, timeout=30, what=f"the second burst's threads back to {before} + 2")
    cpu = _cpu_s()
    time.sleep(2.0)
    assert _cpu_s() - cpu < 0.5, "nobody is connected: the server is idle (no ghost animating its plant)"
    students = [Student(app.url) for _ in range(10)]
    try:
        wait_until(lambda: len(app.sessions) == 10, timeout=120, what="ten real tabs served")
        assert app.turned_away == 0, "nobody is told the lab is full"
    finally:
        for s in students:
            s.close()
    wait_until(lambda: not app.sessions, timeout=60, what="the ten tabs closed")
    wait_until(lambda: threads() <= before + 2, timeout=60, what="the threads given back")


def _send(student: Student, message: dict) -> None:
    asyncio.run_coroutine_threadsafe(student.ws.send(msgspec.msgpack.encode(message)), student.loop).result(30)


def _connect(app):
    student = Student(app.url)
    session = wait_until(lambda: next(iter(app.sessions.values()), None), what="the session")
    wait_until(lambda: session.run is not None and session.run.stopped, what="the default run")
    return student, session


def test_an_upload_aimed_at_a_slider_is_dropped_unread(app, capfd):
    student, session = _connect(app)
    try:
        gamma = session.controls["gamma"].handles[0]
        rss = rss_mib()
        part = b"x" * 2**20
        _send(student, {"type": "FileTransferStartUpload", "source_component_uuid": gamma._impl.uuid,
                        "transfer_uuid": "t", "filename": "big.bin", "mime_type": "application/octet-stream",
                        "part_count": 200, "size_bytes": 200 * 2**20})
        for i in range(200):
            _send(student, {"type": "FileTransferPart", "source_component_uuid": gamma._impl.uuid,
                            "transfer_uuid": "t", "part_index": i, "content": part})
        wait_until(lambda: "takes a file" in session.status.content, what="the refusal in the page")
        time.sleep(1.0)
        assert rss_mib() - rss < 60, "200 MB sent; nothing of it kept"
        assert not app.server.gui._current_file_upload_states and not session.client.gui._current_file_upload_states
        err = capfd.readouterr().err
        assert err.count("takes a file") == 1 and "Traceback" not in err, err[:2000]
        assert gamma.value == 0.98
    finally:
        student.close()


@pytest.mark.parametrize("value", ["x" * 2**20, [1, 2, 3], {"a": 1}, None, "0.5", True])
def test_values_viser_cannot_cast_are_refused_in_one_short_line(app, capfd, value):
    student, session = _connect(app)
    try:
        gamma = session.controls["gamma"].handles[0]
        first = session.run
        capfd.readouterr()
        for _ in range(30):
            _send(student, {"type": "GuiUpdateMessage", "uuid": gamma._impl.uuid, "updates": {"value": value}})
        wait_until(lambda: "γ" in session.status.content and "⚠" in session.status.content, what="the refusal")
        time.sleep(0.5)
        err = capfd.readouterr().err
        assert "Traceback" not in err and len(err) < 600 and err.count("\n") <= 1, err[:2000]
        assert session.run is first and gamma.value == 0.98 and session.config.gamma == 0.98
    finally:
        student.close()


def test_only_a_control_s_value_can_be_sent(app, capfd):
    """viser sets any attribute of a handle's state a message names (its callbacks, its props): refused."""
    student, session = _connect(app)
    try:
        gamma = session.controls["gamma"].handles[0]
        callbacks = list(gamma._impl.update_cb)
        for field in ("update_cb", "props", "removed", "min"):
            _send(student, {"type": "GuiUpdateMessage", "uuid": gamma._impl.uuid, "updates": {field: []}})
        wait_until(lambda: "can be sent" in session.status.content, what="the refusal")
        assert gamma._impl.update_cb == callbacks and not gamma._impl.removed and gamma.min == 0.5
        _send(student, {"type": "GuiUpdateMessage", "uuid": gamma._impl.uuid, "updates": {"value": 0.95}})
        wait_until(lambda: session.config.gamma == 0.95, what="a good value still accepted")
        assert "Traceback" not in capfd.readouterr().err
    finally:
        student.close()


def test_drawing_into_a_removed_scene_is_a_no_op():
    import mujoco

    from lab import ASSETS_DIR
    from lab.ui.scene import PlantView

    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        model = mujoco.MjModel.from_xml_path(str(ASSETS_DIR / "mjcf" / "pendulum.xml"))
        data = mujoco.MjData(model)
        view = PlantView(server.scene, model, 1.0)
        view.update(data)
        view.root.remove()  # what a closing tab's teardown does under the drawing thread
        view.update(data)  # no RuntimeError: Cannot assign to 'position' on a removed FrameHandle
        assert all(f._impl.removed for f in view.frames.values())
        assert np.all(np.isfinite(data.xpos))
    finally:
        server.stop()


@pytest.mark.parametrize("text, says", [
    ("gamma=" + "9" * 100_000, "at most 10000"),
    ("gamma=" + "[" * 5000 + "]" * 5000, "nested 5000 deep"),
    ("gamma=" + "1" * 5001, "more digits than this lab reads"),
    ("gamma=0.3", "gamma"),
])
def test_a_preset_the_page_would_refuse_is_refused_in_the_console(text, says):
    """The teacher sees the refusal beside the push button, in one short line; nothing is pushed."""
    from types import SimpleNamespace

    from lab.lessons import resolve
    from lab.ui.console import TeacherConsole
    from lab.ui.limits import Limits

    lesson = resolve("pendulum-fuzzy-q-iteration")
    pushed = []
    console = object.__new__(TeacherConsole)
    console.app = SimpleNamespace(lessons={lesson.id: lesson}, limits=Limits(), live_sessions=lambda: [])
    console.classroom = SimpleNamespace(push=lambda *a: pushed.append(a))
    w = {"lesson": SimpleNamespace(value=lesson.id), "params": SimpleNamespace(value=text), "locks": {},
         "lock_lesson": SimpleNamespace(value=False), "said": SimpleNamespace(content="")}
    console._push(w)
    assert w["said"].content.startswith("⚠ not pushed") and says in w["said"].content, w["said"].content[:300]
    assert len(w["said"].content) < 400 and not pushed
