"""The web server's contracts that need no browser: loopback by default, a busy port is an error."""

import socket
import subprocess
import sys

import pytest

from browser import free_port
from lab.ui.app import LabApp, PortInUse


def test_binds_loopback_by_default_and_refuses_a_busy_port(tmp_path):
    app = LabApp(port=free_port(), runs_dir=tmp_path)
    try:
        assert app.url == f"http://127.0.0.1:{app.port}"
        with socket.create_connection(("127.0.0.1", app.port), timeout=5):
            pass
        with pytest.raises(PortInUse, match=f"port {app.port} on 127.0.0.1 is already in use"):
            LabApp(port=app.port, runs_dir=tmp_path)
    finally:
        app.stop()


def test_server_script_reports_a_busy_port_in_one_line(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        r = subprocess.run([sys.executable, "server.py", "--port", str(port), "--runs-dir", str(tmp_path)],
                           capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.strip() == (
        f"lab: port {port} on 127.0.0.1 is already in use (Address already in use); "
        "stop the other server or pass --port with a free port")


def test_unknown_default_lesson_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown lesson 'nope'"):
        LabApp(port=free_port(), lesson="nope", runs_dir=tmp_path)
