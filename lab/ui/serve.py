"""Command line of the web server (server.py and `lab serve`)."""

import argparse
import sys
import time
from pathlib import Path

from lab.config import ConfigError
from lab.ui.app import DEFAULT_LESSON, LabApp, PortInUse


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    parser = parser or argparse.ArgumentParser(prog="server.py", description="Serve Bellman Lab in the browser")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080); a busy port is an error")
    parser.add_argument("--lesson", default=DEFAULT_LESSON, help=f"lesson a new tab opens (default {DEFAULT_LESSON})")
    parser.add_argument("--runs-dir", type=Path, default=Path("runs"), help="where each run's recording goes")
    parser.add_argument("--no-animation", action="store_true", help="start tabs with the plant animation off")
    return parser


def serve(args) -> int:
    try:
        app = LabApp(args.host, args.port, args.lesson, args.runs_dir, animate=not args.no_animation)
    except (PortInUse, ValueError, ConfigError) as err:
        print(f"lab: {err}", file=sys.stderr)
        return 2
    print(f"Bellman Lab serving {app.url}  (lesson {args.lesson}; recordings in {args.runs_dir}/; Ctrl-C stops)",
          flush=True)
    try:
        while True:
            time.sleep(1.0)
    except KeyboardInterrupt:
        print("stopping: closing sessions and their recordings", file=sys.stderr)
    finally:
        app.stop()
    return 0


def main(argv: list[str] | None = None) -> int:
    return serve(build_parser().parse_args(argv))
