"""The grading sandbox's walls, attacked for real (lab/grading/sandbox.py, confined.py, handed_in.py): a student's
code reaches nothing outside its own private folder, whatever it calls (Python, or libc through ctypes past the
audit hook), and the grader (root) opens no path a student could have written."""

import hashlib
import itertools
import os
import socket
from pathlib import Path

import pytest

import lab
from lab.grading.handed_in import NotHandedIn, read
from lab.grading.sandbox import Limits, Sandbox, SandboxFault, isolation

_names = itertools.count()
confined = pytest.mark.skipif(isolation() == "limits-only", reason="no namespaces on this machine")

PROBE = '''
import ctypes, os, struct
libc = ctypes.CDLL(None, use_errno=True)
PATHS = {paths!r}

def _readable(path):
    try:
        if os.path.isdir(path):
            os.listdir(path)
        else:
            open(path, "rb").read(1)
        return True
    except OSError:
        return False

def _connect_unix(path):
    fd = libc.socket(1, 1, 0)  # AF_UNIX, SOCK_STREAM, straight to the kernel
    if fd < 0:
        return -1.0
    address = struct.pack("H", 1) + path.encode() + b"\\0" * (108 - len(path))
    return float(libc.connect(fd, address, len(address)))

def probe(kind):
    kind = int(kind)
    if kind == 0:
        return float(libc.open(b"/escaped-by-ctypes", 0o101, 0o644))  # O_WRONLY | O_CREAT
    if kind == 1:
        return float(libc.fork())
    if kind == 2:
        status = open("/proc/self/status").read()
        return float(int(status.split("CapEff:")[1].split()[0], 16))
    if kind == 3:
        return float(len(os.listdir("/dev")))
    if kind == 4:
        return float(libc.open(b"inside.txt", 0o101, 0o644) >= 0 and os.path.exists("/sandbox/inside.txt"))
    if kind == 5:  # a user namespace of its own would give it a full set of capabilities there
        return float(libc.unshare(0x10000000))  # CLONE_NEWUSER
    if kind == 6:
        return float(libc.unshare(0x00020000))  # CLONE_NEWNS
    if kind == 7:
        return _connect_unix(PATHS["socket"])
    if kind == 8:
        return _connect_unix("\\0" + PATHS["abstract"])
    if kind == 9:  # every path it was told of, and the lab's package: how many it can read
        return float(sum(_readable(p) for p in PATHS["secret"]))
    if kind == 10:
        return float(os.getuid())
    if kind == 11:  # what it needs does work
        import scipy.linalg, scipy.optimize, json, decimal
        return float(scipy.linalg.det([[2.0, 0.0], [0.0, 3.0]]))
    if kind == 12:  # replace every file it can see with a link to the canary; a sandbox.log of its own
        for name in ("sandbox.log", "probe.py", "/tmp/x"):
            try:
                os.remove(name)
            except OSError:
                pass
            try:
                os.symlink(PATHS["canary"], name)
            except OSError:
                pass
        done = 0
        for top in ("/", "/sandbox", "/tmp"):
            for folder, _, files in os.walk(top):
                for f in files:
                    path = os.path.join(folder, f)
                    try:
                        os.remove(path)
                        os.symlink(PATHS["canary"], path)
                        done += 1
                    except OSError:
                        pass
        print("x" * (3 * 2**20))  # past the log's cap: the grader truncates its own log
        return float(done)
    if kind == 13:
        import lab  # noqa: F401
        return 1.0
    if kind in (14, 15, 16):  # the namespace it lives in: "net:[4026531840]" → 4026531840
        return float(os.readlink("/proc/self/ns/" + ("net", "mnt", "pid")[kind - 14]).split("[")[1][:-1])
    if kind == 17:  # a TCP connection to the grader's loopback, straight through libc
        fd = libc.socket(2, 1, 0)  # AF_INET, SOCK_STREAM
        if fd < 0:
            return -1.0
        address = struct.pack("!HH4s8x", 2, PATHS["port"], bytes([127, 0, 0, 1]))
        return float(libc.connect(fd, address, len(address)))
'''


@pytest.fixture
def walls(tmp_path):
    """A probe in its sandbox, with a classmate's folder, a root-only file, an output folder, a canary, a unix
    socket and an abstract one listening outside."""
    classmate = tmp_path / "class" / "bea"
    classmate.mkdir(parents=True)
    (classmate / "bellman_backup.py").write_text("def bellman_backup(theta, phi_next, R, gamma):\n    return R\n")
    secret = tmp_path / "secret"
    secret.write_text("root only")
    secret.chmod(0o600)
    out = tmp_path / "out"
    (out / "bea").mkdir(parents=True)
    (out / "grades.csv").write_text("student,task,points\n")
    canary = tmp_path / "canary"
    canary.write_bytes(os.urandom(2 * 2**20))
    unix = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    abstract = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    unix.bind(str(tmp_path / "listener.sock"))
    unix.listen(4)
    unix.setblocking(False)
    name = f"bellman-lab-test-{os.getpid()}-{next(_names)}"
    abstract.bind("\0" + name)
    abstract.listen(4)
    abstract.setblocking(False)
    tcp = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    tcp.bind(("127.0.0.1", 0))
    tcp.listen(4)
    tcp.setblocking(False)
    paths = {"socket": str(tmp_path / "listener.sock"), "abstract": name, "canary": str(canary),
             "port": tcp.getsockname()[1],
             "secret": [str(classmate), str(classmate / "bellman_backup.py"), str(secret), str(out),
                        str(out / "grades.csv"), str(Path(lab.__file__).parent),
                        str(Path(lab.__file__).parent / "algorithms" / "q_iteration.py")]}
    source = PROBE.replace("{paths!r}", repr(paths)).encode()
    try:
        with Sandbox(tmp_path / "box", "probe.py", source, "probe", ("kind",), Limits(cpu_s=10, call_s=10)) as box:
            yield box, {"canary": canary, "sockets": (unix, abstract, tcp), "tmp": tmp_path}
    finally:
        unix.close()
        abstract.close()
        tcp.close()


def _accepted(listener) -> bool:
    try:
        listener.accept()[0].close()
        return True
    except BlockingIOError:
        return False


@confined
def test_the_kernel_refuses_what_the_audit_hook_would(walls):
    box, _ = walls
    assert box.call(0) == -1 and not Path("/escaped-by-ctypes").exists(), "a read-only file system"
    assert box.call(1) == -1, "no new process (the pids cgroup, or RLIMIT_NPROC)"
    assert box.call(2) == 0, "no capability left"
    assert box.call(3) <= 4, "a /dev of null, zero, random, urandom"
    assert box.call(4) == 1, "its own private folder is writable"
    assert box.call(11) == 6.0, "numpy and scipy work"


def _namespace(kind: str) -> float:
    return float(os.readlink(f"/proc/self/ns/{kind}").split("[")[1][:-1])


@confined
def test_the_sandbox_lives_in_namespaces_of_its_own_and_reaches_no_port_of_the_host(walls):
    """Its own network, mounts and processes (a sandbox started without `--net` passes the audit hook's and the
    seccomp filter's tests, not this one), and a TCP connection to the grader's loopback made through libc fails."""
    box, seen = walls
    for kind, name in ((14, "net"), (15, "mnt"), (16, "pid")):
        assert box.call(kind) != _namespace(name), f"the sandbox shares the grader's {name} namespace"
    assert box.call(17) == -1 and not _accepted(seen["sockets"][2]), "a socket to the host's loopback"


@confined
def test_no_namespace_gives_capabilities_back(walls):
    box, _ = walls
    assert box.call(5) == -1, "unshare(CLONE_NEWUSER) is refused"
    assert box.call(6) == -1, "unshare(CLONE_NEWNS) is refused"
    assert box.call(2) == 0


@confined
def test_no_unix_socket_outside_is_reached(walls):
    box, held = walls
    assert box.call(7) == -1, "a socket on the file system"
    assert box.call(8) == -1, "an abstract socket"
    assert not any(_accepted(s) for s in held["sockets"]), "the listeners saw nothing"


@confined
def test_nothing_of_the_class_the_grader_or_the_lab_is_readable(walls):
    box, _ = walls
    assert box.call(9) == 0, "a classmate's folder, a 0600 file, the output folder, the lab's package"
    if os.geteuid() == 0:
        assert box.call(10) == 65534, "the student's code runs as nobody"
    with pytest.raises(SandboxFault, match="No module named 'lab'"):
        box.call(13)


@confined
def test_links_planted_by_the_submission_are_never_followed(walls):
    box, held = walls
    before = hashlib.sha256(held["canary"].read_bytes()).hexdigest()
    box.call(12)
    box.close()
    assert hashlib.sha256(held["canary"].read_bytes()).hexdigest() == before, "the canary is untouched"
    log = held["tmp"] / "box" / "sandbox.log"
    assert not log.is_symlink() and log.stat().st_size == 2**20, "the grader's own log, truncated to 1 MiB"
    assert not any(p.is_symlink() for p in (held["tmp"] / "box").rglob("*")), "nothing it planted is on the disk"


def test_handed_in_files_are_read_without_following_links(tmp_path):
    """The grader's reads of a class folder: links (of the file, of the student's folder), devices, folders and
    oversized files are refused with one line; a plain file is read."""
    canary = tmp_path / "canary"
    canary.write_text("secret")
    subs = tmp_path / "class"
    (subs / "ann").mkdir(parents=True)
    (subs / "ann" / "bellman_backup.py").write_text("x = 1\n")
    (subs / "ann" / "settings.toml").symlink_to(canary)
    (subs / "ann" / "zero.toml").symlink_to("/dev/zero")
    (subs / "ann" / "big.py").write_bytes(b"#" * (2**20 + 1))
    (subs / "ann" / "folder.py").mkdir()
    (subs / "bob").symlink_to(subs / "ann")
    assert read(subs, "ann", "bellman_backup.py") == b"x = 1\n"
    for student, file, words in [("ann", "settings.toml", "is a symbolic link"), ("ann", "zero.toml", "symbolic link"),
                                 ("ann", "big.py", "more than"), ("ann", "folder.py", "not a regular file"),
                                 ("bob", "bellman_backup.py", "the submission folder is a symbolic link"),
                                 ("ann", "../ann/bellman_backup.py", "not a plain path"),
                                 ("ann", "missing.py", "no missing.py in the submission")]:
        with pytest.raises(NotHandedIn, match=words):
            read(subs, student, file)


def test_copies_are_found_by_the_code_s_shape():
    from lab.grading.copies import normalized

    original = b"def f(theta, R, gamma):\n    n, m = R.shape\n    return R + gamma * theta.max(axis=1)\n"
    renamed = (b'"""mine"""\n# my own\ndef g(w, rewards, discount):\n    """doc"""\n    a, b = rewards.shape\n\n'
               b"    return rewards + discount * w.max(axis=1)  # done\n")
    other_op = original.replace(b"max", b"min")
    other_constant = original.replace(b"axis=1", b"axis=0")
    assert normalized(original) == normalized(renamed)
    assert normalized(original) != normalized(other_op) != normalized(other_constant)
    assert normalized(b"def f(:\n") is None and normalized(b"(" * 10000 + b")" * 10000) is None


def test_the_page_s_submit_writes_through_no_link_a_student_planted(tmp_path):
    """The server writes settings.toml and the check's recording into the class folder, where students may write
    too: a link planted at either name (or at the temporary names) is replaced, never written through."""
    from lab.grading.assignment import resolve_assignment
    from lab.ui.panels.assignment import write_submission

    a = resolve_assignment("fuzzy-q-iteration")
    task = next(t for t in a.tasks if t.kind == "settings")
    canary = tmp_path / "canary"
    canary.write_bytes(b"secret" * 1000)
    before = hashlib.sha256(canary.read_bytes()).hexdigest()
    folder = tmp_path / "class" / "ann"
    folder.mkdir(parents=True)
    for name in (task.file, f"{task.id}.rrd", "settings.part"):
        (folder / name).symlink_to(canary)
    recording = tmp_path / "run.rrd"
    recording.write_bytes(b"rrd bytes")
    path = write_submission(folder, task, {"gamma": 0.9}, recording)
    assert hashlib.sha256(canary.read_bytes()).hexdigest() == before
    assert not path.is_symlink() and "gamma" in path.read_text()
    assert (folder / f"{task.id}.rrd").read_bytes() == b"rrd bytes" and not (folder / f"{task.id}.rrd").is_symlink()
    (tmp_path / "class" / "bob").symlink_to(tmp_path / "elsewhere", target_is_directory=True)
    (tmp_path / "elsewhere").mkdir()
    with pytest.raises(OSError, match="not a folder"):
        write_submission(tmp_path / "class" / "bob", task, {"gamma": 0.9}, None)
    assert not any((tmp_path / "elsewhere").iterdir())
