"""The `lab` command (also `python -m lab`): run lessons headless and list them.

    lab run LESSON [--set key=value]... [--seed N] [--out DIR] [--force] [--quiet]
    lab lessons
    lab serve [--host 127.0.0.1] [--port 8080] [--lesson ID]

Exit codes: 0 done, 1 the algorithm refused its data or the files could not be written,
2 invalid input, 130 Ctrl-C, 143 SIGTERM. Heavy modules are imported inside `main`, after the
signal handlers are installed, so that Ctrl-C at any moment ends with one line.
"""

import argparse
import json
import sys

from lab import signals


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
    run.add_argument("--out", help="output folder (default runs/<time>-<lesson>/); a folder that "
                     "already holds a run is refused unless --force")
    run.add_argument("--force", action="store_true", help="overwrite the run already in --out")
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
    import numpy as np

    from lab.algorithms.errors import AlgorithmError
    from lab.config import parse_sets
    from lab.files import OutputError, prepare_output, remove_if_empty
    from lab.lessons import resolve
    from lab.runner import Interrupted, default_out_dir, run_lesson

    signals.check()
    overrides = parse_sets(args.set)
    if args.seed is not None:
        overrides["seed"] = args.seed
    lesson = resolve(args.lesson)
    config = lesson.experiment_config(overrides)
    out = prepare_output(args.out if args.out is not None else default_out_dir(lesson.id), force=args.force)
    try:
        result = run_lesson(lesson.id, config, out, show_progress=not args.quiet)
    except Interrupted as stop:
        s = stop.summary
        if not s:
            remove_if_empty(out)
        done = f"after {s['iterations']} iterations; partial run in {out}" if s else "before the run started"
        print(f"lab: {stop.reason} {done}", file=sys.stderr)
        return stop.code
    except OutputError as err:
        print(f"lab: {err}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"lab: out of memory; partial run in {out} (use a smaller grid or fewer samples)", file=sys.stderr)
        return 1
    except (AlgorithmError, np.linalg.LinAlgError) as err:  # anything else is a bug and shows its traceback
        key = config.spec.remedy(err) if isinstance(err, AlgorithmError) else None
        where = f" (change {key})" if key else ""
        print(f"lab: the algorithm stopped: {str(err).rstrip('.')}{where}; partial run in {out}", file=sys.stderr)
        return 1
    if not args.quiet:
        s = result.summary
        brief = {k: s[k] for k in ("lesson", "algorithm", "iterations", "converged", "evaluation", "wall_time_s")}
        print(json.dumps(brief, indent=2))
        print(f"summary:   {out / 'summary.json'}\nrecording: {s['recording']}  (open it with: rerun {s['recording']})")
    return 0


def main(argv: list[str] | None = None) -> int:
    signals.install()
    try:
        return _main(argv)
    except KeyboardInterrupt as err:
        print("lab: interrupted before the run started; nothing written", file=sys.stderr)
        return signals.exit_code(err)
    except BrokenPipeError:  # `lab lessons | head`
        return 0


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    from lab.config import ConfigError
    from lab.files import BadOutput, OutputError

    try:
        if args.command == "serve":
            from lab.ui.serve import serve

            return serve(args)
        return cmd_lessons() if args.command == "lessons" else cmd_run(args)
    except ConfigError as err:
        print(f"lab: {err}", file=sys.stderr)
        return 2
    except OutputError as err:  # a bad path is invalid input; a full or unwritable disk is not
        print(f"lab: {err}", file=sys.stderr)
        return 2 if isinstance(err, BadOutput) else 1


if __name__ == "__main__":
    sys.exit(main())
