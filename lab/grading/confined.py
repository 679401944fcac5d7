"""The sandboxed process: a student's function behind a pipe, in a file system, user and system-call view of its own.

Started by lab/grading/sandbox.py as a plain script (`python -I confined.py ...`, never `-m lab...`): it imports
nothing of the lab, so that nothing of the lab's is in its memory or on its file system once it is confined.
In fresh namespaces (network, mounts, processes; a user namespace when the grader is not root), before it
reads a byte of the student's code, it:

1. builds a new root on a small tmpfs and pivots into it: read-only binds of the interpreter's standard
   library, the system's shared libraries and numpy's and scipy's packages (every other site-packages folder
   hidden under an empty tmpfs: no lab, no other package), a /dev of null, zero, random and urandom, a /proc of
   its own process namespace, and one small writable tmpfs: /sandbox (its working folder, where the student's
   file is written, and /sandbox/tmp, its TMPDIR). Nothing of the host's file system is writable, and no
   student folder, output folder, socket or secret of the host's is there to be read or reached;
2. drops every capability for good (an empty bounding set, no_new_privs) and, as root, becomes the user
   nobody (65534), so that even what the view shows is read with no rights of the grader's;
3. installs a seccomp filter refusing new namespaces (unshare, setns, clone with CLONE_NEW*), sockets of every
   family, mounts, ptrace, io_uring, bpf, keyrings and perf events: nothing it can call gives it back a
   capability or a way out;
4. sets resource limits (CPU seconds, address space, file size, open files, no new process or thread).

Then it loads the student's file and answers calls: arguments come pickled from the grader (which trusts
itself); answers go back as their shape and float64 bytes (the grader parses nothing else). Its student-written
text (an exception's message) goes back cut to MAX_SAID characters.
"""

import ctypes
import glob
import os
import pickle
import platform
import resource
import signal
import struct
import sys
import sysconfig

import numpy as np

NOBODY = 65534
MAX_SOURCE = 2**20  # bytes of a student's file
MAX_SAID = 400  # characters of a student's exception text sent back
ROOT_TMPFS, WORK_TMPFS = "size=4m,mode=755", "size=32m,mode=700"
WORK = "/sandbox"
TMP = "/sandbox/tmp"  # TMPDIR: the grader's folders (a CI clone, a venv) may lie under /tmp and be bound there

MS_RDONLY, MS_NOSUID, MS_NODEV, MS_NOEXEC, MS_REMOUNT, MS_BIND, MS_REC = 1, 2, 4, 8, 32, 4096, 16384
MS_PRIVATE = 1 << 18
MNT_DETACH = 2


# -- 1. the file system view -----------------------------------------------------------------------------------
class _Mounts:
    def __init__(self):
        self.libc = ctypes.CDLL(None, use_errno=True)

    def mount(self, source, target, fstype, flags, data=None) -> None:
        enc = [s.encode() if isinstance(s, str) else s for s in (source, target, fstype, data)]
        if self.libc.mount(enc[0], enc[1], enc[2], ctypes.c_ulong(flags), enc[3]) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"mount {source} on {target}: {os.strerror(err)}")

    def bind_readonly(self, source: str, target: str) -> None:
        self.mount(source, target, None, MS_BIND | MS_REC)
        self.mount(None, target, None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)

    def pivot_root(self, new: str, old: str) -> None:
        number = {"x86_64": 155, "aarch64": 41}.get(platform.machine())
        if number is None or self.libc.syscall(number, new.encode(), old.encode()) != 0:
            raise OSError(ctypes.get_errno(), "pivot_root")


def _inside(path: str, folder: str) -> bool:
    return path == folder or path.startswith(folder.rstrip("/") + "/")


def _outermost(paths) -> list[str]:
    """The paths with every one that lies inside another dropped."""
    kept: list[str] = []
    for p in sorted(set(paths), key=len):
        if not any(_inside(p, k) for k in kept):
            kept.append(p)
    return kept


def _view(packages: list[str]) -> tuple[list[str], list[str], list[str]]:
    """(folders bound read-only, site-packages folders hidden, package folders bound back into them)."""
    python = [os.path.realpath(sysconfig.get_paths()[k]) for k in ("stdlib", "platstdlib")]
    system = [p for p in ("/usr/lib", "/usr/lib64", "/usr/lib32", "/lib", "/lib64", "/usr/local/lib")
              if os.path.isdir(p) and not os.path.islink(p)]
    bound = _outermost(python + system)
    sites = {os.path.realpath(p) for p in sys.path if p and p.rstrip("/").endswith(("site-packages", "dist-packages"))}
    sites |= {os.path.dirname(p) for p in packages}
    for folder in bound:  # the base interpreter's and the system's, on sys.path or not (a venv's base, Debian's)
        for pattern in ("site-packages", "dist-packages", "python3*/site-packages", "python3*/dist-packages"):
            sites |= {os.path.realpath(p) for p in glob.glob(os.path.join(folder, pattern)) if os.path.isdir(p)}
    hidden = _outermost(s for s in sites if any(_inside(s, b) for b in bound))
    return bound, hidden, [os.path.realpath(p) for p in packages if os.path.exists(p)]


def _confine_files(root: str, source: bytes, file: str, packages: list[str]) -> None:
    """Pivot into a new root on a tmpfs mounted at `root` (a folder of the grader's), holding only what
    Python needs, read-only, and the student's file in /sandbox (owned by nobody where it can be)."""
    m = _Mounts()
    bound, hidden, allowed = _view(packages)
    m.mount(None, "/", None, MS_REC | MS_PRIVATE)
    m.mount("tmpfs", root, "tmpfs", MS_NOSUID | MS_NODEV, ROOT_TMPFS)

    def at(path: str) -> str:
        return root + path

    for link in ("/lib", "/lib64", "/bin"):  # merged-/usr systems: /lib → usr/lib
        if os.path.islink(link):
            os.symlink(os.readlink(link), at(link))
    for folder in bound:
        os.makedirs(at(folder), exist_ok=True)
        m.bind_readonly(folder, at(folder))
    for site in hidden:  # an empty, read-only folder over every site-packages the view would show
        m.mount("tmpfs", at(site), "tmpfs", MS_NOSUID | MS_NODEV, "size=64k,mode=755")
    for package in allowed:
        os.makedirs(at(package), exist_ok=True)
        m.bind_readonly(package, at(package))
    for site in hidden:
        m.mount(None, at(site), None, MS_REMOUNT | MS_RDONLY | MS_NOSUID | MS_NODEV)
    if os.path.isfile("/etc/ld.so.cache"):  # how the dynamic loader finds a shared library by name
        os.makedirs(at("/etc"), exist_ok=True)
        open(at("/etc/ld.so.cache"), "w").close()
        m.bind_readonly("/etc/ld.so.cache", at("/etc/ld.so.cache"))
    os.makedirs(at("/dev"), exist_ok=True)
    m.mount("tmpfs", at("/dev"), "tmpfs", MS_NOSUID | MS_NOEXEC, "size=64k,mode=755")
    for name in ("null", "zero", "random", "urandom"):
        open(at(f"/dev/{name}"), "w").close()
        m.mount(f"/dev/{name}", at(f"/dev/{name}"), None, MS_BIND)
    m.mount(None, at("/dev"), None, MS_REMOUNT | MS_RDONLY | MS_NOSUID | MS_NOEXEC)
    os.makedirs(at("/proc"), exist_ok=True)
    try:  # a /proc of its own process namespace (where the kernel allows one)
        m.mount("proc", at("/proc"), "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC)
    except OSError:
        pass
    os.makedirs(at(WORK), exist_ok=True)
    m.mount("tmpfs", at(WORK), "tmpfs", MS_NOSUID | MS_NODEV | MS_NOEXEC, WORK_TMPFS)
    os.mkdir(at(TMP))  # in the working tmpfs, not at /tmp: the grader's own files may live under /tmp
    with open(at(f"{WORK}/{file}"), "wb") as f:
        f.write(source)
    try:
        for folder in (WORK, TMP):
            os.chown(at(folder), NOBODY, NOBODY)
    except OSError:  # a user namespace mapping only the grader's own user: the sandbox stays that user
        pass
    os.makedirs(at("/.old"))
    m.pivot_root(root, at("/.old"))
    os.chdir("/")
    if m.libc.umount2(b"/.old", MNT_DETACH) != 0:
        raise OSError(ctypes.get_errno(), "umount /.old")
    os.rmdir("/.old")
    m.mount(None, "/", None, MS_REMOUNT | MS_BIND | MS_RDONLY | MS_NOSUID | MS_NODEV)


# -- 2. no capability, no rights -------------------------------------------------------------------------------
def _drop_privileges() -> None:
    """No capability left, none to be had again; as root of the namespaces, the user nobody."""
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in range(64):
        libc.prctl(24, cap, 0, 0, 0)  # PR_CAPBSET_DROP
    libc.prctl(38, 1, 0, 0, 0)  # PR_SET_NO_NEW_PRIVS
    try:  # the user namespace of a grader that is not root maps only its own user: it stays that one
        os.setgroups([])
        os.setresgid(NOBODY, NOBODY, NOBODY)
        os.setresuid(NOBODY, NOBODY, NOBODY)
    except OSError:
        pass
    libc.prctl(4, 1, 0, 0, 0)  # PR_SET_DUMPABLE: its own /proc/self stays its own to read

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]

    if libc.capset(ctypes.byref(Header(0x20080522, 0)), (Data * 2)()) != 0:
        raise OSError(ctypes.get_errno(), "capset")


# -- 3. the system calls it may not make -----------------------------------------------------------------------
CLONE_NEW = 0x7E020000  # CLONE_NEWNS | NEWCGROUP | NEWUTS | NEWIPC | NEWUSER | NEWPID | NEWNET
SYSCALLS = {  # refused with EPERM (clone3 with ENOSYS: its flags are in memory a filter cannot read)
    "x86_64": (0xC000003E, dict(socket=41, unshare=272, setns=308, mount=165, umount2=166, pivot_root=155,
                                chroot=161, ptrace=101, add_key=248, request_key=249, keyctl=250, bpf=321,
                                userfaultfd=323, perf_event_open=298, io_uring_setup=425, io_uring_enter=426,
                                io_uring_register=427, open_tree=428, move_mount=429, fsopen=430, fsconfig=431,
                                fsmount=432, fspick=433, mount_setattr=442), 56),
    "aarch64": (0xC00000B7, dict(socket=198, unshare=97, setns=268, mount=40, umount2=39, pivot_root=41,
                                 chroot=51, ptrace=117, add_key=217, request_key=218, keyctl=219, bpf=280,
                                 userfaultfd=282, perf_event_open=241, io_uring_setup=425, io_uring_enter=426,
                                 io_uring_register=427, open_tree=428, move_mount=429, fsopen=430, fsconfig=431,
                                 fsmount=432, fspick=433, mount_setattr=442), 220),
}
CLONE3 = 435


def seccomp_program(machine: str) -> list[tuple[int, int, int, int]] | None:
    """The classic-BPF filter as (code, jt, jf, k) rows, or None where this architecture has no table."""
    if machine not in SYSCALLS:
        return None
    arch, refused, clone = SYSCALLS[machine]
    LD, JEQ, JGE, JSET, RET = 0x20, 0x15, 0x35, 0x45, 0x06
    ALLOW, KILL, EPERM, ENOSYS = 0x7FFF0000, 0x80000000, 0x00050000 | 1, 0x00050000 | 38
    rows: list[tuple] = [(LD, 0, 0, 4), (JEQ, 1, 0, arch), (RET, 0, 0, KILL), (LD, 0, 0, 0)]
    if machine == "x86_64":  # the x32 ABI's numbers
        rows.append((JGE, "eperm", 0, 0x40000000))
    rows += [(JEQ, "eperm", 0, nr) for nr in refused.values()]
    rows += [(JEQ, "enosys", 0, CLONE3), (JEQ, 0, "allow", clone), (LD, 0, 0, 16), (JSET, "eperm", 0, CLONE_NEW),
             ("allow", RET, 0, 0, ALLOW), ("eperm", RET, 0, 0, EPERM), ("enosys", RET, 0, 0, ENOSYS)]
    labels = {r[0]: i for i, r in enumerate(rows) if isinstance(r[0], str)}
    rows = [r[1:] if isinstance(r[0], str) else r for r in rows]
    return [(code, labels[jt] - i - 1 if isinstance(jt, str) else jt, labels[jf] - i - 1 if isinstance(jf, str)
             else jf, k) for i, (code, jt, jf, k) in enumerate(rows)]


def _install_seccomp() -> bool:
    program = seccomp_program(platform.machine())
    if program is None:
        return False

    class Filter(ctypes.Structure):
        _fields_ = [("code", ctypes.c_uint16), ("jt", ctypes.c_uint8), ("jf", ctypes.c_uint8), ("k", ctypes.c_uint32)]

    class Program(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.POINTER(Filter))]

    rows = (Filter * len(program))(*[Filter(*r) for r in program])
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(22, 2, ctypes.byref(Program(len(program), rows)), 0, 0) != 0:  # PR_SET_SECCOMP, FILTER
        raise OSError(ctypes.get_errno(), "seccomp")
    return True


# -- 4. limits -------------------------------------------------------------------------------------------------
def _limit(cpu_s: float, memory_mb: int, confined: bool) -> None:
    cpu = max(1, int(cpu_s + 0.999))
    resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 1))
    resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))
    resource.setrlimit(resource.RLIMIT_FSIZE, (16 * 2**20, 16 * 2**20))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    resource.setrlimit(resource.RLIMIT_NOFILE, (64, 64))
    if confined:  # with no capability left, this binds root too: no new process or thread
        resource.setrlimit(resource.RLIMIT_NPROC, (1, 1))


def _audit(folder: str):
    """Clear reasons for what the operating system refuses anyway (the hook is a message, not the fence)."""
    def hook(event: str, args: tuple) -> None:
        if event in ("socket.__new__", "socket.connect", "socket.bind", "socket.sendto"):
            raise PermissionError("tried to open a socket: the sandbox has no network and reaches no socket")
        if event in ("os.fork", "os.forkpty", "os.posix_spawn", "os.spawn", "os.exec", "os.system",
                     "subprocess.Popen", "_thread.start_new_thread"):
            raise PermissionError(f"tried to start a process or thread ({event}): the sandbox allows none")
        if event == "open" and len(args) > 1 and isinstance(args[0], (str, bytes)):
            mode, flags = args[1], args[2] if len(args) > 2 else 0
            writes = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
                isinstance(flags, int) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT))
            path = os.path.abspath(os.fsdecode(args[0]))
            if writes and not _inside(path, folder):
                raise PermissionError(f"tried to write {path}: the sandbox writes only in {folder}")
    return hook


def said(text: object) -> str:
    """A student's text as the grader may show it: one line, printable, at most MAX_SAID characters."""
    line = " ".join("".join(c if c.isprintable() else " " for c in str(text)).split())
    return line if len(line) <= MAX_SAID else line[:MAX_SAID - 1] + "…"


# -- the protocol ----------------------------------------------------------------------------------------------
def _encode(a: np.ndarray) -> bytes:
    """An answer: its number of dimensions, its shape, then its float64 values (little-endian)."""
    return struct.pack(f"!B{a.ndim}Q", a.ndim, *a.shape) + np.ascontiguousarray(a, dtype="<f8").tobytes()


def _send(w, kind: bytes, payload: bytes) -> None:
    w.write(kind + struct.pack("!Q", len(payload)) + payload)


def _read_frame(reader, limit: int) -> bytes | None:
    header = reader.read(8)
    if len(header) < 8:
        return None
    size = struct.unpack("!Q", header)[0]
    if size > limit:
        return None
    data = b""
    while len(data) < size:
        chunk = reader.read(size - len(data))
        if not chunk:
            return None
        data += chunk
    return data


def main(argv: list[str]) -> None:
    r_fd, w_fd, root, file, function, params, cpu_s, memory_mb, isolation, packages = argv
    reader, writer = os.fdopen(int(r_fd), "rb", buffering=0), os.fdopen(int(w_fd), "wb", buffering=0)

    def fail(reason: str) -> None:
        _send(writer, b"E", reason.encode())
        os._exit(0)

    sys.dont_write_bytecode = True
    import scipy.sparse  # noqa: F401  (what the functions take; imported before the view shrinks)

    source = _read_frame(reader, MAX_SOURCE)
    if source is None:
        os._exit(0)
    confined = isolation != "limits-only"
    if confined:
        try:
            _confine_files(root, source, file, packages.split(os.pathsep) if packages else [])
            _drop_privileges()
            _install_seccomp()
        except OSError as err:
            fail(f"the sandbox could not confine itself ({err}); the grader's machine needs fixing")
        work = WORK
    else:
        work = root
        with open(os.path.join(root, file), "wb") as f:
            f.write(source)
    _limit(float(cpu_s), int(memory_mb), confined)
    os.environ.clear()  # an empty environment, but for the one thread a numerical library may start with
    os.environ.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    if confined:
        os.environ["TMPDIR"] = TMP
    os.chdir(work)
    import importlib.util
    import inspect
    import traceback

    def out_of_cpu(signum, frame) -> None:
        fail(f"used more than its {float(cpu_s):g} s of CPU time")

    signal.signal(signal.SIGXCPU, out_of_cpu)
    sys.addaudithook(_audit(work))
    try:
        spec = importlib.util.spec_from_file_location("submission", os.path.join(work, file))
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    except SyntaxError as err:
        fail(f"{file} has a syntax error at line {err.lineno}: {said(err.msg)}")
    except MemoryError:
        fail(f"{file} ran out of memory while loading (limit {memory_mb} MB)")
    except BaseException as err:
        fail(f"{file} failed while loading: {type(err).__name__}: {said(err)}")
    fn = getattr(module, function, None)
    wanted = f"{function}({', '.join(params.split(','))})"
    if not callable(fn):
        fail(f"{file} defines no function {function}; write {wanted}")
    try:
        inspect.signature(fn).bind(*params.split(","))
    except TypeError:
        fail(f"wrong signature: {file} defines {function}{said(inspect.signature(fn))}, the task asks for {wanted}")
    except ValueError:
        pass
    _send(writer, b"R", b"")
    last: list = []
    while True:
        data = _read_frame(reader, 2**40)
        if data is None:
            os._exit(0)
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
            where = f" ({file}, line {lines[-1]})" if lines else ""
            fail(f"{function} raised {type(err).__name__}{where}: {said(err)}")
        _send(writer, b"A", _encode(result))


if __name__ == "__main__":
    main(sys.argv[1:])
