"""The web server's contracts that need no browser: loopback by default, a busy port is an error."""

import signal
import socket
import subprocess
import sys

import pytest
from browser import free_port

from lab.ui.app import LabApp, PortInUse


def listening_addresses(port: int) -> set[str]:
    """The local addresses (hex, as the kernel writes them) of every socket listening on the port."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in open(table).read().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                found.add(address)
    return found


def test_binds_loopback_by_default_and_refuses_a_busy_port(tmp_path):
    app = LabApp(port=free_port(), runs_dir=tmp_path)
    try:
        assert app.url == f"http://127.0.0.1:{app.port}"
        assert listening_addresses(app.port) == {"0100007F"}  # 127.0.0.1 only: no 0.0.0.0, no other interface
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


@pytest.mark.parametrize("args, says", [
    (["--port", "99999"], "--port: must be in 1…65535 (got 99999)"),
    (["--port", "0"], "--port: must be in 1…65535 (got 0)"),
    (["--host", "999.1.1.1"], "--host: '999.1.1.1' is not an address or a host name this machine knows"),
    (["--host", "192.0.2.1"], "--host: cannot serve on 192.0.2.1"),  # a valid address, not this machine's
    (["--runs-dir", "/dev/null"], "--runs-dir /dev/null: is a file"),
])
def test_bad_server_arguments_get_one_line(tmp_path, args, says):
    r = subprocess.run([sys.executable, "server.py", "--runs-dir", str(tmp_path), *args],
                       capture_output=True, text=True, timeout=60)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1 and says in lines[0] and "Traceback" not in r.stderr, r.stderr


def start_server(tmp_path, port: int) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "server.py", "--port", str(port), "--runs-dir", str(tmp_path / "runs"),
                             "--no-animation"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for _ in range(20):  # viser prints its banner first
        if "Bellman Lab serving" in proc.stdout.readline():
            return proc
    proc.kill()
    raise AssertionError(f"the server never said it was serving: {proc.communicate(timeout=30)[1]}")


@pytest.mark.slow
def test_sigterm_finishes_every_tabs_run_and_a_restart_takes_the_same_port(tmp_path):
    from browser import wait_until
    from student import Student
    from test_cli_robustness import complete_run

    port = free_port()
    proc = start_server(tmp_path, port)
    try:
        students = [Student(f"http://127.0.0.1:{port}") for _ in range(2)]
        runs = tmp_path / "runs"
        wait_until(lambda: runs.exists() and len(list(runs.glob("tab*/*"))) >= 2, what="a run for each tab")
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 143 and "Traceback" not in err, err
    assert "recordings: " in err and " MB in " in err  # the disk use, said at exit
    folders = list(runs.glob("tab*/*"))
    assert len(folders) >= 2
    for folder in folders:
        complete_run(folder)
    for s in students:
        s.close()
    # The port had clients a moment ago (its sockets linger in TIME_WAIT): a new server must still take it.
    again = start_server(tmp_path, port)
    again.send_signal(signal.SIGINT)
    again.communicate(timeout=60)
    assert again.returncode == 0
