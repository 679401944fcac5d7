"""Command line of the web server (server.py and `lab serve`).

SIGTERM stops the server as Ctrl-C does: every open tab's run is finished into its folder
(summary.json, params.npz, run.rrd) before the process exits.
"""

import argparse
import sys
import time
from pathlib import Path

from lab.common import signals
from lab.lessons import DEFAULT_LESSON
from lab.ui.limits import add_flags, from_args


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(prog="server.py", description="Serve Bellman Lab in the browser")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8080, help="port, 1…65535 (default 8080); a busy port is an error")
    parser.add_argument("--lesson", default=DEFAULT_LESSON, help=f"lesson a new tab opens (default {DEFAULT_LESSON})")
    parser.add_argument("--runs-dir", type=Path, default=Path("runs"), help="where each run's recording goes")
    parser.add_argument("--no-animation", action="store_true", help="start tabs with the plant animation off")
    parser.add_argument("--teacher", action="store_true", help="also serve the teacher's console (on --teacher-port, "
                        "behind a token printed at start)")
    parser.add_argument("--teacher-port", type=int, help="port of the teacher's console (default: --port + 1)")
    parser.add_argument("--submissions", type=Path, metavar="DIR", help="where an assignment's Submit button writes "
                        "(DIR/<student>/settings.toml and the check's recording: what `lab grade` reads)")
    parser.add_argument("--executor", metavar="ADDRESS", help="compute runs on the Dask cluster whose scheduler is at "
                        "ADDRESS (e.g. tcp://10.0.0.5:8786; needs pip install -e '.[cluster]'); default: --workers "
                        "processes on this machine")
    add_flags(parser)
    return parser


def serve(args) -> int:
    from lab.common.files import prepare_runs_dir
    from lab.compute.cluster import open_executor
    from lab.compute.executor import ExecutorUnavailable
    from lab.spec.config import ConfigError
    from lab.ui.app import LabApp, PortInUse

    try:
        runs_dir = prepare_runs_dir(args.runs_dir)
        limits = from_args(args)
        teacher_port = (args.teacher_port or args.port + 1) if args.teacher else None
        executor = open_executor(args.executor, limits.workers) if args.executor else None
        app = LabApp(args.host, args.port, args.lesson, runs_dir, animate=not args.no_animation, limits=limits,
                     teacher_port=teacher_port, executor=executor, submissions=args.submissions)
    except (PortInUse, ValueError, ConfigError, OSError, ExecutorUnavailable) as err:
        print(f"lab: {err}", file=sys.stderr)
        return 2
    code = 0
    where = (f"the Dask cluster at {args.executor} ({app.executor.size} workers)" if args.executor
             else f"{app.executor.size} worker processes")
    args.started = True  # from here on an interrupt that escapes is a second one during the stop, not a failed start
    try:  # from the banner on, Ctrl-C is a normal stop (a client may send it the moment it reads the banner)
        print(f"Bellman Lab serving {app.url}  (lesson {args.lesson}; runs computed by {where}; recordings in {runs_dir}/<tab>/, at most {limits.session_disk_mb:g} MB a tab and "
              f"{limits.disk_mb:g} MB in all; Ctrl-C stops)", flush=True)
        if app.console is not None:
            print(f"teacher's console: {app.console.url}  token: {app.token}  (for the teacher only: it pushes "
                  "presets and locks controls; the students' address is the one above)", flush=True)
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt as stop:
        code = 0 if not isinstance(stop, signals.Terminated) else signals.exit_code(stop)
        print("stopping: finishing every tab's run and its recording", file=sys.stderr, flush=True)
    finally:
        try:
            with signals.deferred_signals():
                app.stop()
                print(f"recordings: {app.store.usage()} under {runs_dir}/", file=sys.stderr, flush=True)
        except KeyboardInterrupt:
            pass  # a second Ctrl-C (or a supervisor's second signal) while stopping: the stop is complete
    return code


def main(argv: list[str] | None = None) -> int:
    signals.install()
    args = None
    try:
        args = build_parser().parse_args(argv)
        return serve(args)
    except KeyboardInterrupt as stop:
        if not getattr(args, "started", False):  # (a second Ctrl-C while the first one's stop ran: it has finished)
            print("lab: interrupted before the server started", file=sys.stderr)
        return signals.exit_code(stop)
