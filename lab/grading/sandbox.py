"""Student code in a separate, confined process, called over a pipe: `Sandbox(folder, file, source, function, ...)`.

The grader never imports a submission, and never opens a path a student could have written: it reads the
submission once, with no symbolic link followed and a bounded size (lab/grading/handed_in.py), and sends its
bytes down the pipe. The sandboxed process (lab/grading/confined.py, a plain script that imports nothing of
the lab) starts in fresh namespaces (`unshare --net --mount --pid --fork --kill-child`; as a user who is not
root, in a user namespace too) and, before it reads the student's code:
1. pivots into a new root of its own on a tmpfs: read-only, the standard library, the shared libraries and
   numpy's and scipy's packages only (no lab, no other package, no student's or grader's folder, no socket of
   the host's); a private /sandbox holding the student's file and a private /tmp, both small tmpfs;
2. drops every capability for good (an empty bounding set, no_new_privs) and becomes the user nobody;
3. refuses, by a seccomp filter, new namespaces, sockets, mounts, ptrace, io_uring, bpf, keyrings;
4. gets resource limits: CPU seconds, address space, file size and open files, and no new process or thread
   (a cgroup of the pids controller allowing none more, where the machine has one; RLIMIT_NPROC too);
5. starts with an empty environment.
Answers come back as their shape and float64 values (the grader trusts nothing the student's process sends:
no pickle, no text parsed, a bounded size, the shape it expects). A wall-clock deadline per call ends a hang;
the grader kills the namespace when done. The student's prints go to `folder/sandbox.log` (opened by the
grader, never by the student), cut to MAX_LOG bytes.

Where `unshare` cannot make namespaces (a container without the rights), the sandbox runs with the limits of 4
and 5 only, in `folder/work`, and `Sandbox.isolation` says so; the grades record it.
"""

import os
import pickle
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


CONFINED = Path(__file__).with_name("confined.py")
ALLOWED = ("numpy", "scipy")  # the packages a submission may import, with their bundled libraries


@cache
def _packages() -> str:
    """The folders of the packages the sandbox shows (and of their wheels' bundled shared libraries)."""
    import importlib.util

    folders = []
    for name in ALLOWED:
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            folder = Path(list(spec.submodule_search_locations)[0]).resolve()
            folders += [str(p) for p in (folder, folder.with_name(f"{name}.libs")) if p.is_dir()]
    return os.pathsep.join(folders)


def _unshare() -> list[str]:
    user = [] if os.geteuid() == 0 else ["--user", "--map-root-user"]
    return ["unshare", *user, "--net", "--mount", "--pid", "--fork", "--kill-child"]


class Sandbox:
    """One student's function, loaded in its own confined process. Use as a context manager; `call` it.

    `folder` is the grader's own (created here, empty): it holds the sandbox's log and the mount point of its
    root. `file` is the name the student's module has in the sandbox, `source` its bytes."""

    def __init__(self, folder: Path, file: str, source: bytes, function: str, params: tuple[str, ...],
                 limits: Limits = Limits()):
        self.folder, self.function, self.limits = Path(folder), function, limits
        self.folder.mkdir(parents=True, exist_ok=False)
        root = self.folder / ("root" if isolation() != "limits-only" else "work")
        root.mkdir(mode=0o700)
        self.isolation = isolation()
        self.deadline = time.monotonic() + limits.wall_s
        self.calls = 0
        ours_r, theirs_w = os.pipe()
        theirs_r, ours_w = os.pipe()
        command = [sys.executable, "-I", str(CONFINED), str(theirs_r), str(theirs_w), str(root), file, function,
                   ",".join(params), str(limits.cpu_s), str(limits.memory_mb), self.isolation, _packages()]
        if self.isolation != "limits-only":
            command = _unshare() + command
        # the wrapper (then unshare) and the sandbox's one thread; a fork or a thread more is refused
        self.cgroup = _pids_cgroup(2 if self.isolation != "limits-only" else 1)
        if self.cgroup is not None:
            command = ["/bin/sh", "-c", 'echo $$ > "$0/cgroup.procs" && exec "$@"', str(self.cgroup), *command]
        self.log = os.fdopen(os.open(self.folder / "sandbox.log",
                                     os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600), "wb")
        env = {"PATH": "/usr/bin:/bin", "LANG": "C.UTF-8", "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
               "MKL_NUM_THREADS": "1"}
        self.process = subprocess.Popen(command, pass_fds=(theirs_r, theirs_w), stdin=subprocess.DEVNULL,
                                        stdout=self.log, stderr=subprocess.STDOUT, env=env, cwd=self.folder,
                                        start_new_session=True)
        os.close(theirs_r)
        os.close(theirs_w)
        self.reader, self.writer = os.fdopen(ours_r, "rb", buffering=0), os.fdopen(ours_w, "wb", buffering=0)
        self.last: list = []  # the previous call's arguments: an argument that is the same object is not resent
        try:
            self.writer.write(struct.pack("!Q", len(source)) + source)
        except OSError:
            pass  # it died at start: __enter__ says why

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
        """Kill the sandboxed process and its group, and reap it."""
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        self.process.wait(10)

    def close(self) -> None:
        """Kill the process, remove its cgroup and cut its log to MAX_LOG bytes (through the open descriptor)."""
        self.kill()
        if self.log.closed:
            return
        if self.cgroup is not None:
            for _ in range(50):  # its tasks leave the group as the kernel reaps them
                try:
                    self.cgroup.rmdir()
                    break
                except OSError:
                    time.sleep(0.02)
        try:
            if os.fstat(self.log.fileno()).st_size > MAX_LOG:  # by its descriptor: no path is opened again
                self.log.truncate(MAX_LOG)
        except OSError:
            pass
        for f in (self.reader, self.writer, self.log):
            try:
                f.close()
            except OSError:
                pass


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
