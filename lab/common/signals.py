"""SIGTERM handled like Ctrl-C, and both held back while a run's files are written.

`timeout`, systemd, docker and batch schedulers stop a process with SIGTERM; the lab treats it
as Ctrl-C (raising `Terminated`, a KeyboardInterrupt), so the same code writes the partial run.
While `deferred_signals()` is active (writing summary.json, params.npz and the recording) both
signals are only noted, and raised as soon as the files are complete.
"""

import contextlib
import ctypes
import signal
import sys
import threading

STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}
EXIT_CODES = {signal.SIGINT: 130, signal.SIGTERM: 143}


requested: int | None = None  # the first stop signal received; some libraries swallow KeyboardInterrupt


class Terminated(KeyboardInterrupt):
    """SIGTERM: stop as Ctrl-C does (exit code 143 instead of 130)."""


def _raise(signum, frame):
    global requested
    requested = requested or signum
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def check() -> None:
    """Raise the stop signal received earlier, in case an import or a library caught its KeyboardInterrupt."""
    if requested is not None:
        raise Terminated() if requested == signal.SIGTERM else KeyboardInterrupt()


def install() -> None:
    """Ctrl-C and SIGTERM raise in the main thread, whatever a library imported before set them to.

    A signal that lands in a callback Python cannot raise from (a weakref callback of the import system, a
    __del__) is "ignored" by Python, with a traceback on stderr: it is kept in `requested` and raised by the next
    `check()`, so the traceback is left out."""
    for s in STOP_SIGNALS:
        signal.signal(s, _raise)
    previous = sys.unraisablehook
    if getattr(previous, "lab_quiet", False):
        return

    def quiet(unraisable) -> None:
        if requested is not None and isinstance(unraisable.exc_value, KeyboardInterrupt):
            return
        previous(unraisable)

    quiet.lab_quiet = True  # type: ignore[attr-defined]
    sys.unraisablehook = quiet


def stop_behind(err: BaseException) -> KeyboardInterrupt | None:
    """The stop signal an exception stands for, or None. A signal that lands while compiled code runs comes back
    as numba's `SystemError: CPUDispatcher(...) returned a result with an exception set` (the handler's
    KeyboardInterrupt is the exception set): that is the stop, not a failure."""
    if isinstance(err, KeyboardInterrupt):
        return err
    if isinstance(err, SystemError) and (requested is not None or isinstance(err.__context__, KeyboardInterrupt)):
        return Terminated() if requested == signal.SIGTERM else KeyboardInterrupt()
    return None


def hold() -> None:
    """From now on a stop signal is only noted (`requested`): the process has its answer and is exiting."""
    def note(signum, frame) -> None:
        global requested
        requested = requested or signum
    for s in STOP_SIGNALS:
        if signal.getsignal(s) is not signal.SIG_IGN:
            signal.signal(s, note)


def ignore() -> None:
    """The process has its exit code: ignore stop signals from here on. Python's finalization puts every handler
    the program set back to the default (which ends the process by the signal: exit -2, no word) but leaves an
    ignored signal ignored."""
    for s in STOP_SIGNALS:
        signal.signal(s, signal.SIG_IGN)


def clear_unhandled_mark() -> None:
    """CPython marks a KeyboardInterrupt that leaves code run by PyRun_String (extension modules run Python source
    that way while they import) as unhandled, and then ends the process by SIGINT at exit even when the lab caught
    it and returns 130. Running one statement through the same C path clears that mark."""
    ctypes.pythonapi.PyRun_SimpleString(b"pass")


def code_of(signum: int) -> int:
    """The exit code of a process stopped by the signal: 130 for SIGINT, 143 for SIGTERM."""
    return EXIT_CODES[signal.Signals(signum)]


def exit_code(err: KeyboardInterrupt) -> int:
    """The exit code of a handled stop (130 or 143); CPython's mark of an unhandled interrupt cleared."""
    clear_unhandled_mark()
    return EXIT_CODES[signal.SIGTERM if isinstance(err, Terminated) else signal.SIGINT]


@contextlib.contextmanager
def deferred_signals():
    """Note Ctrl-C and SIGTERM instead of raising them for the duration; the first one noted is raised after."""
    if threading.current_thread() is not threading.main_thread():
        yield  # Python runs signal handlers in the main thread only
        return
    noted: list[int] = []
    ignored = {s for s in STOP_SIGNALS if signal.getsignal(s) is signal.SIG_IGN}  # a worker process: left ignored
    previous = {s: signal.signal(s, lambda signum, frame: noted.append(signum)) for s in STOP_SIGNALS - ignored}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    if noted:
        handler = previous[noted[0]]
        if callable(handler):
            handler(noted[0], None)
        raise KeyboardInterrupt()
