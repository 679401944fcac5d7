"""Student code in a separate, confined process, called over a pipe: `Sandbox(folder, source, function, limits)`.

The grader never imports a submission. It starts `python -I -m lab.grading.sandbox` in fresh namespaces
(`unshare --net --mount --pid --fork --kill-child`; as a user who is not root, in a user namespace too), and
that process, before it reads the student's file:
1. sees a file system that is read-only everywhere except its own folder (each mount remounted read-only, the
   folder bound writable), a /proc of its own and a /dev with null, zero, random and urandom only;
2. has no network (a network namespace of its own, with no interface up);
3. drops every capability, for good (an empty bounding set, no_new_privs): root of its namespaces can neither
   undo 1 and 2 nor start processes beyond its limit;
4. gets resource limits: CPU seconds (RLIMIT_CPU), address space (RLIMIT_AS), file size and open files, and
   no new process or thread (a cgroup of the pids controller allowing none more, where the machine has one;
   else RLIMIT_NPROC, which does not bind root);
5. starts with an empty environment, in its folder.
Then it loads the student's file from its folder, checks the function's signature and answers calls: the
grader sends arguments (pickle: the grader trusts itself), the sandbox answers with an array as its shape and
float64 values (the grader trusts nothing the student's process sends: no pickle, no text parsed, a bounded
size, the shape it expects). A wall-clock deadline per call ends a hang; the grader kills the namespace when done.

Where `unshare` cannot make namespaces (a container without the rights), the sandbox runs with the limits of 4
and 5 only and `Sandbox.isolation` says so; the grades record it.
"""

import ctypes
import os
import pickle
import resource
import shutil
import signal
import struct
import subprocess
import sys
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

MAX_REPLY = 256 * 2**20  # bytes of one answer
MAX_LOG = 2**20  # bytes of the student's prints kept


class SandboxFault(Exception):
    """The submission's code failed: one line for its feedback."""


@dataclass(frozen=True)
class Limits:
    cpu_s: float = 60.0
    memory_mb: int = 2048
    wall_s: float = 120.0  # the whole session's wall clock
    call_s: float = 30.0  # one call's wall clock


@cache
def isolation() -> str:
    """'namespaces' (as root: network, mounts, processes), 'user-namespaces' (not root: the same in
    a user namespace, where the process stays root of its namespace) or 'limits-only'."""
    if shutil.which("unshare") is None:
        return "limits-only"
    probe = subprocess.run(_unshare() + ["true"], capture_output=True)
    if probe.returncode == 0:
        return "namespaces" if os.geteuid() == 0 else "user-namespaces"
    return "limits-only"


_cgroups = iter(range(1, 10**9))


def _pids_cgroup(tasks: int) -> Path | None:
    """A new cgroup of the pids controller allowing `tasks` tasks (processes and threads), or None where this
    machine gives none. RLIMIT_NPROC does not bind root, a cgroup does."""
    for root in (Path("/sys/fs/cgroup/pids"), Path("/sys/fs/cgroup")):
        if not (root / "cgroup.procs").exists():
            continue
        group = root / f"bellman-lab-{os.getpid()}-{next(_cgroups)}"
        try:
            group.mkdir()
            (group / "pids.max").write_text(str(tasks))
            return group
        except OSError:
            try:
                group.rmdir()
            except OSError:
                pass
    return None


def _unshare() -> list[str]:
    user = [] if os.geteuid() == 0 else ["--user", "--map-root-user"]
    return ["unshare", *user, "--net", "--mount", "--pid", "--fork", "--kill-child"]


class Sandbox:
    """One student's function, loaded in its own confined process. Use as a context manager; `call` it."""

    def __init__(self, folder: Path, source: Path, function: str, params: tuple[str, ...], limits: Limits = Limits()):
        self.folder, self.function, self.limits = Path(folder), function, limits
        self.folder.mkdir(parents=True, exist_ok=True)
        self.file = self.folder / source.name
        shutil.copyfile(source, self.file)  # the sandbox reads its own copy, in its own folder
        self.isolation = isolation()
        self.deadline = time.monotonic() + limits.wall_s
        self.calls = 0
        ours_r, theirs_w = os.pipe()
        theirs_r, ours_w = os.pipe()
        command = [sys.executable, "-I", "-m", "lab.grading.sandbox", str(theirs_r), str(theirs_w), str(self.folder),
                   self.file.name, function, ",".join(params), str(limits.cpu_s), str(limits.memory_mb),
                   self.isolation]
        if self.isolation != "limits-only":
            command = _unshare() + command
        # the wrapper (then unshare) and the sandbox's one thread; a fork or a thread more is refused
        self.cgroup = _pids_cgroup(2 if self.isolation != "limits-only" else 1)
        if self.cgroup is not None:
            command = ["/bin/sh", "-c", 'echo $$ > "$0/cgroup.procs" && exec "$@"', str(self.cgroup), *command]
        self.log = open(self.folder / "sandbox.log", "wb")
        env = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
               "MKL_NUM_THREADS": "1"}
        self.process = subprocess.Popen(command, pass_fds=(theirs_r, theirs_w), stdin=subprocess.DEVNULL,
                                        stdout=self.log, stderr=subprocess.STDOUT, env=env, cwd=self.folder,
                                        start_new_session=True)
        os.close(theirs_r)
        os.close(theirs_w)
        self.reader, self.writer = os.fdopen(ours_r, "rb", buffering=0), os.fdopen(ours_w, "wb", buffering=0)
        self.last: list = []  # the previous call's arguments: an argument that is the same object is not resent

    def __enter__(self) -> "Sandbox":
        try:
            kind, payload = self._read(self.limits.call_s + 20.0)  # the imports, then the student's file
        except BaseException:
            self.close()
            raise
        if kind != b"R":
            self.close()
            raise SandboxFault(payload.decode(errors="replace") if kind == b"E" else "the sandbox did not start")
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def call(self, *args):
        """The student's function of `args`: an ndarray (or a float, as a 0-d array)."""
        same = [i for i, a in enumerate(args) if i < len(self.last) and a is self.last[i]]
        sent = [None if i in same else a for i, a in enumerate(args)]
        self.last = list(args)
        frame = pickle.dumps((same, sent), protocol=pickle.HIGHEST_PROTOCOL)
        try:
            self.writer.write(struct.pack("!Q", len(frame)) + frame)
        except (BrokenPipeError, OSError):
            raise SandboxFault(self._death()) from None
        self.calls += 1
        kind, payload = self._read(self.limits.call_s)
        if kind == b"E":
            raise SandboxFault(payload.decode(errors="replace"))
        if kind != b"A":
            raise SandboxFault("the sandbox answered something that is not an array")
        return _decode(payload, self.function)

    def _read(self, timeout: float) -> tuple[bytes, bytes]:
        deadline = min(time.monotonic() + timeout, self.deadline)
        header = self._read_exactly(9, deadline)
        kind, size = header[:1], struct.unpack("!Q", header[1:])[0]
        if size > MAX_REPLY:
            raise SandboxFault(f"{self.function} returned {size / 2**20:.0f} MB, more than the "
                               f"{MAX_REPLY / 2**20:.0f} MB an answer may hold")
        return kind, self._read_exactly(size, deadline)

    def _read_exactly(self, n: int, deadline: float) -> bytes:
        import select

        out = bytearray()
        while len(out) < n:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self.reader], [], [], left)[0]:
                self.kill()
                if time.monotonic() >= self.deadline:
                    raise SandboxFault(f"took longer than the task's {self.limits.wall_s:g} s (wall clock)")
                raise SandboxFault(f"one call of {self.function} took longer than {self.limits.call_s:g} s "
                                   "(wall clock): a hang or an endless loop?")
            chunk = self.reader.read(min(n - len(out), 1 << 20))
            if not chunk:
                raise SandboxFault(self._death())
            out += chunk
        return bytes(out)

    def _death(self) -> str:
        """Why the sandbox's process ended, as the submission's feedback."""
        try:
            code = self.process.wait(5)
        except subprocess.TimeoutExpired:
            self.kill()
            return "the sandbox stopped answering"
        if code in (-signal.SIGXCPU, 128 + signal.SIGXCPU, 152):
            return f"used more than its {self.limits.cpu_s:g} s of CPU time"
        if code < 0 or code > 128:
            sig = -code if code < 0 else code - 128
            return f"the process running it crashed ({signal.Signals(sig).name})"
        return f"the process running it exited (code {code}) before it answered"

    def kill(self) -> None:
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.process.wait(10)

    def close(self) -> None:
        self.kill()
        if self.cgroup is not None:
            for _ in range(50):  # its tasks leave the group as the kernel reaps them
                try:
                    self.cgroup.rmdir()
                    break
                except OSError:
                    time.sleep(0.02)
        for f in (self.reader, self.writer, self.log):
            try:
                f.close()
            except OSError:
                pass
        log = self.folder / "sandbox.log"
        if log.exists() and log.stat().st_size > MAX_LOG:
            with open(log, "r+b") as kept:
                kept.truncate(MAX_LOG)


# -- the sandboxed process --------------------------------------------------------------------------------------
MS_RDONLY, MS_NOSUID, MS_NODEV, MS_NOEXEC, MS_REMOUNT, MS_BIND, MS_REC = 1, 2, 4, 8, 32, 4096, 16384
MS_PRIVATE, MS_NOATIME, MS_NODIRATIME, MS_RELATIME, MS_STRICTATIME = 1 << 18, 1024, 2048, 1 << 21, 1 << 24
FLAGS = {"nosuid": MS_NOSUID, "nodev": MS_NODEV, "noexec": MS_NOEXEC, "noatime": MS_NOATIME,
         "nodiratime": MS_NODIRATIME, "relatime": MS_RELATIME, "strictatime": MS_STRICTATIME}


def _libc_mount():
    libc = ctypes.CDLL(None, use_errno=True)

    def mount(source, target, fstype, flags, data=None) -> bool:
        enc = [s.encode() if isinstance(s, str) else s for s in (source, target, fstype, data)]
        return libc.mount(enc[0], enc[1], enc[2], ctypes.c_ulong(flags), enc[3]) == 0

    return libc, mount


def _confine_files(folder: str) -> None:
    """In the new mount namespace: every mount read-only but `folder`; a fresh /proc of the new process
    namespace, read-only; a /dev holding only null, zero, random and urandom and an empty private /dev/shm."""
    libc, mount = _libc_mount()
    old_dev = os.path.join(folder, ".dev")
    mount(None, "/", None, MS_REC | MS_PRIVATE)
    mount(folder, folder, None, MS_BIND)
    os.mkdir(old_dev)
    mount("/dev", old_dev, None, MS_BIND | MS_REC)
    for line in reversed(open("/proc/self/mountinfo").read().splitlines()):
        fields = line.split()
        target, options = fields[4].replace("\\040", " "), fields[5].split(",")
        if target == folder or target.startswith(("/proc", "/dev", old_dev)):
            continue
        mount(None, target, None, MS_REMOUNT | MS_BIND | MS_RDONLY | sum(FLAGS.get(o, 0) for o in options))
    if not mount("proc", "/proc", "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC):
        mount(None, "/proc", None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC)
    mount("/proc/sys", "/proc/sys", None, MS_BIND | MS_REC)
    mount(None, "/proc/sys", None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV | MS_NOEXEC)
    mount("tmpfs", "/dev", "tmpfs", MS_NOSUID | MS_NOEXEC, "size=64k,mode=755")
    for name in ("null", "zero", "random", "urandom"):
        open(f"/dev/{name}", "w").close()
        mount(f"{old_dev}/{name}", f"/dev/{name}", None, MS_BIND)
    os.mkdir("/dev/shm")
    mount("tmpfs", "/dev/shm", "tmpfs", MS_NOSUID | MS_NODEV, "size=16m")
    libc.umount2(old_dev.encode(), 2)  # MNT_DETACH
    os.rmdir(old_dev)


def _drop_privileges() -> None:
    """No capability left, none to be had again (bounding set emptied, no_new_privs): root of the namespaces
    can then neither undo the mounts nor bring up a network, and RLIMIT_NPROC applies to it."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in range(64):
        libc.prctl(24, cap, 0, 0, 0)  # PR_CAPBSET_DROP
    libc.prctl(38, 1, 0, 0, 0)  # PR_SET_NO_NEW_PRIVS

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]

    if libc.capset(ctypes.byref(Header(0x20080522, 0)), (Data * 2)()) != 0:
        raise OSError(ctypes.get_errno(), "capset")


def _limit(cpu_s: float, memory_mb: int, isolation: str) -> None:
    cpu = max(1, int(cpu_s + 0.999))
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 2**20, 64 * 2**20))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    resource.setrlimit(resource.RLIMIT_NOFILE, (64, 64))
    if isolation != "limits-only":  # with no capability left, this binds root too: no new process or thread
        resource.setrlimit(resource.RLIMIT_NPROC, (1, 1))


def _audit(folder: str):
    """Clear reasons for what the operating system refuses anyway (the hook is a message, not the fence)."""
    def hook(event: str, args: tuple) -> None:
        if event in ("socket.connect", "socket.bind", "socket.sendto"):
            raise PermissionError("tried to open a network connection: the sandbox has no network")
        if event in ("os.fork", "os.forkpty", "os.posix_spawn", "os.spawn", "os.exec", "os.system",
                     "subprocess.Popen", "_thread.start_new_thread"):
            raise PermissionError(f"tried to start a process or thread ({event}): the sandbox allows none")
        if event == "open" and len(args) > 1 and isinstance(args[0], (str, bytes)):
            mode, flags = args[1], args[2] if len(args) > 2 else 0
            writes = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
                isinstance(flags, int) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT))
            path = os.path.abspath(os.fsdecode(args[0]))
            if writes and not (path == folder or path.startswith(folder + os.sep)):
                raise PermissionError(f"tried to write {path}: the sandbox writes only inside its own folder")
    return hook


def _encode(a: np.ndarray) -> bytes:
    """An answer: its number of dimensions, its shape, then its float64 values (little-endian)."""
    return struct.pack(f"!B{a.ndim}Q", a.ndim, *a.shape) + np.ascontiguousarray(a, dtype="<f8").tobytes()


def _decode(payload: bytes, function: str) -> np.ndarray:
    """The grader's reading of an answer: nothing but numbers, of the size the header says (no pickle, no
    parsing of text the student's process wrote)."""
    ndim = payload[0] if payload else 0
    if not payload or ndim > 8 or len(payload) < 1 + 8 * ndim:
        raise SandboxFault(f"{function}'s answer is malformed")
    shape = struct.unpack(f"!{ndim}Q", payload[1:1 + 8 * ndim])
    start = 1 + 8 * ndim
    if len(payload) - start != 8 * int(np.prod(shape, dtype=np.int64)):
        raise SandboxFault(f"{function}'s answer is malformed")
    return np.frombuffer(payload, dtype="<f8", offset=start).reshape(shape).copy()


def _send(w, kind: bytes, payload: bytes) -> None:
    w.write(kind + struct.pack("!Q", len(payload)) + payload)


def _main(argv: list[str]) -> None:
    r_fd, w_fd, folder, file, function, params, cpu_s, memory_mb, isolation = argv
    reader, writer = os.fdopen(int(r_fd), "rb", buffering=0), os.fdopen(int(w_fd), "wb", buffering=0)

    def fail(reason: str) -> None:
        _send(writer, b"E", reason.encode())
        os._exit(0)

    sys.dont_write_bytecode = True
    import scipy.sparse  # noqa: F401  (what the functions take; imported before the limits)

    if isolation != "limits-only":
        _confine_files(folder)
        _drop_privileges()

    _limit(float(cpu_s), int(memory_mb), isolation)
    os.environ.clear()
    os.chdir(folder)
    import importlib.util
    import inspect
    import traceback

    def out_of_cpu(signum, frame) -> None:
        fail(f"used more than its {float(cpu_s):g} s of CPU time")

    signal.signal(signal.SIGXCPU, out_of_cpu)
    sys.addaudithook(_audit(folder))
    try:
        spec = importlib.util.spec_from_file_location("submission", os.path.join(folder, file))
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except SyntaxError as err:
        fail(f"{file} has a syntax error at line {err.lineno}: {err.msg}")
    except MemoryError:
        fail(f"{file} ran out of memory while loading (limit {memory_mb} MB)")
    except BaseException as err:
        fail(f"{file} failed while loading: {type(err).__name__}: {err}")
    fn = getattr(module, function, None)
    wanted = f"{function}({', '.join(params.split(','))})"
    if not callable(fn):
        fail(f"{file} defines no function {function}; write {wanted}")
    try:
        inspect.signature(fn).bind(*params.split(","))
    except TypeError:
        fail(f"wrong signature: {file} defines {function}{inspect.signature(fn)}, the task asks for {wanted}")
    except ValueError:
        pass
    _send(writer, b"R", b"")
    last: list = []
    while True:
        header = reader.read(8)
        if len(header) < 8:
            os._exit(0)
        size = struct.unpack("!Q", header)[0]
        data = b""
        while len(data) < size:
            chunk = reader.read(size - len(data))
            if not chunk:
                os._exit(0)
            data += chunk
        same, sent = pickle.loads(data)
        args = [last[i] if i in same else a for i, a in enumerate(sent)]
        last = args
        try:
            result = np.asarray(fn(*args), dtype=float)
        except MemoryError:
            fail(f"{function} ran out of memory (limit {memory_mb} MB)")
        except RecursionError:
            fail(f"{function} recursed too deeply")
        except BaseException as err:
            lines = [f.lineno for f in traceback.extract_tb(err.__traceback__) if f.filename.endswith(file)]
            fail(f"{function} raised {type(err).__name__}: {err}" + (f" ({file}, line {lines[-1]})" if lines else ""))
        _send(writer, b"A", _encode(result))


if __name__ == "__main__":
    _main(sys.argv[1:])
