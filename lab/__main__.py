"""The `lab` command (also `python -m lab`): run lessons headless and list them.

    lab run LESSON [--set key=value]... [--seed N] [--out DIR] [--quiet]
    lab lessons
    lab serve [--host 127.0.0.1] [--port 8080] [--lesson ID]
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from lab.config import ConfigError, parse_value


def parse_sets(pairs: list[str]) -> dict:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise ConfigError(f"--set takes key=value, got {pair!r}")
        out[key.strip()] = parse_value(value.strip())
    return out


class Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"lab: {message} (see lab --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="lab", description="Bellman Lab: ADP, RL and optimal control lessons")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    run = sub.add_parser("run", help="run a lesson headless and record it")
    run.add_argument("lesson", help="lesson id (see `lab lessons`) or path to a lesson .toml")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a config field by its dotted path, e.g. gamma=0.9 or approximator.grid=[21,11]")
    run.add_argument("--seed", type=int, help="seed of every random draw (same as --set seed=N)")
    run.add_argument("--out", type=Path, help="output folder (default runs/<time>-<lesson>/)")
    run.add_argument("--quiet", action="store_true", help="no progress line and no summary on stdout")
    sub.add_parser("lessons", help="list the lessons")
    from lab.ui.serve import build_parser as serve_parser

    serve_parser(sub.add_parser("serve", help="serve the lab in the browser (same as python server.py)"))
    return parser


def cmd_lessons() -> int:
    from lab.lessons import all_lessons

    for lesson in all_lessons():
        print(f"{lesson.id:32s} {lesson.title}")
    return 0


def cmd_run(args) -> int:
    from lab.lessons import resolve
    from lab.runner import Interrupted, default_out_dir, run_lesson

    overrides = parse_sets(args.set)
    if args.seed is not None:
        overrides["seed"] = args.seed
    lesson = resolve(args.lesson)
    config = lesson.experiment_config(overrides)
    out = args.out or default_out_dir(lesson.id)
    try:
        result = run_lesson(lesson.id, config, out, show_progress=not args.quiet)
    except Interrupted as stop:
        s = stop.summary
        print(f"lab: interrupted after {s['iterations']} iterations; partial run in {out}", file=sys.stderr)
        return 130
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
        print(f"lab: the algorithm stopped: {str(err).rstrip('.')}; partial run in {out}", file=sys.stderr)
        return 1
    if not args.quiet:
        s = result.summary
        brief = {k: s[k] for k in ("lesson", "algorithm", "iterations", "converged", "evaluation", "wall_time_s")}
        print(json.dumps(brief, indent=2))
        print(f"summary:   {out / 'summary.json'}\nrecording: {s['recording']}  (open it with: rerun {s['recording']})")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "serve":
            from lab.ui.serve import serve

            return serve(args)
        return cmd_lessons() if args.command == "lessons" else cmd_run(args)
    except ConfigError as err:
        print(f"lab: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
