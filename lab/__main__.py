"""The `lab` command (also `python -m lab`): run lessons headless and list them.

    lab run LESSON [--set key=value]... [--seed N] [--out DIR] [--force] [--quiet]
    lab sweep LESSON --set key=v1,v2,... [--set ...] [--workers N | --executor ADDRESS] [--seed N] [--out DIR] [--force] [--quiet]
    lab lessons
    lab grade ASSIGNMENT SUBMISSIONS [--out DIR] [--jobs N] [--executor ADDRESS] [--quiet]
    lab assignments
    lab serve [--host 127.0.0.1] [--port 8080] [--lesson ID]
    lab view RUN [--port 9090] [--grpc-port 9876] [--host 127.0.0.1]

Exit codes: 0 done, 1 the algorithm refused its data or the files could not be written,
2 invalid input, 130 Ctrl-C, 143 SIGTERM. Heavy modules are imported inside `main`, after the
signal handlers are installed, so that Ctrl-C at any moment ends with one line.
"""

import argparse
import json
import os
import sys

from lab.common import signals


class Parser(argparse.ArgumentParser):
    """argparse's parser, with a usage error said in one line that points to `lab --help` (exit code 2)."""
    def error(self, message):
        self.exit(2, f"lab: {message} (see lab --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The `lab` command line: run, lessons, sweep, grade, assignments and view, with their options."""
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
    grade = sub.add_parser("grade", help="grade a class's submissions of an assignment (one folder per student)")
    grade.add_argument("assignment", help="assignment id (see `lab assignments`) or path to an assignment .toml")
    grade.add_argument("submissions", help="folder of submissions: one folder per student, named after them")
    grade.add_argument("--out", help="where grades.csv, grades.json, report.html and the runs go "
                       "(default runs/grades-<assignment>/); grading into it again skips unchanged submissions")
    grade.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                       help="runs and sandboxes at once (default: one per core)")
    grade.add_argument("--executor", metavar="ADDRESS", help="compute the runs and the sandboxed code tasks on the "
                       "Dask cluster whose scheduler is at ADDRESS (its workers must see SUBMISSIONS and --out at "
                       "the same paths)")
    grade.add_argument("--quiet", action="store_true", help="no progress line and no table on stdout")
    sub.add_parser("assignments", help="list the assignments")
    sweep = sub.add_parser("sweep", help="run a lesson for every combination of settings, in parallel")
    sweep.add_argument("lesson", help="lesson id (see `lab lessons`) or path to a lesson .toml")
    sweep.add_argument("--set", action="append", default=[], metavar="KEY=V1,V2,...",
                       help="a setting and its values, e.g. gamma=0.9,0.95,0.99 or approximator.grid=[11,7],[41,21]; "
                       "the sweep runs the cross product of all --set")
    sweep.add_argument("--seed", type=int, help="seed of every run")
    sweep.add_argument("--workers", type=int, help="worker processes (default: one per core, at most one per run)")
    sweep.add_argument("--executor", metavar="ADDRESS", help="compute on the Dask cluster whose scheduler is at "
                       "ADDRESS (pip install -e '.[cluster]'); its workers must see --out at the same path")
    sweep.add_argument("--out", help="output folder (default runs/<time>-<lesson>-sweep/)")
    sweep.add_argument("--force", action="store_true", help="write into --out even if it holds files")
    sweep.add_argument("--quiet", action="store_true", help="no progress line and no table on stdout")
    sub.add_parser("lessons", help="list the lessons")
    view = sub.add_parser("view", help="open a run's recording in Rerun's web viewer (prints the address)")
    view.add_argument("run", help="a run folder (with its run.rrd) or an .rrd file")
    view.add_argument("--host", default="127.0.0.1", help="address the viewer listens on (default 127.0.0.1)")
    view.add_argument("--port", type=int, default=9090, help="the web viewer's HTTP port (default 9090)")
    view.add_argument("--grpc-port", type=int, default=9876, help="the port the recording is served on "
                      "(default 9876)")
    from lab.ui.serve import build_parser as serve_parser

    serve_parser(sub.add_parser("serve", help="serve the lab in the browser (same as python server.py)"))
    return parser


def cmd_lessons() -> int:
    """`lab lessons`: every lesson's id and title, in the course's order."""
    from lab.lessons import all_lessons

    for lesson in all_lessons():
        print(f"{lesson.id:32s} {lesson.title}")
    return 0


def cmd_run(args) -> int:
    """`lab run LESSON`: configure through the Python API, run headless into the output folder, say what ran; an
    interruption or a typed stop of the algorithm is reported in one line with its exit code."""
    import numpy as np

    from lab.algorithms.errors import AlgorithmError
    from lab.api import configure
    from lab.common.files import OutputError, prepare_output, remove_if_empty
    from lab.compute.executor import ExecutorJobs
    from lab.runs.runner import Interrupted, default_out_dir, run_lesson
    from lab.spec.config import parse_sets, reads

    signals.check()
    overrides = parse_sets(args.set)
    lesson, config = configure(args.lesson, overrides, args.seed)  # the Python API's (lab/api.py)
    out = prepare_output(args.out if args.out is not None else default_out_dir(lesson.id), force=args.force)
    jobs = ExecutorJobs()  # worker processes only for a lesson that spreads its preparation (the wheeled study)
    try:
        with reads() as read:
            result = run_lesson(lesson.id, config, out, show_progress=not args.quiet, source=tuple(lesson.source),
                                jobs=jobs)
        _ran(args, lesson, overrides, read, result, out)
    except Interrupted as stop:
        s = stop.summary
        if not s:
            remove_if_empty(out)
        done = (f"after the run had ended; the complete run is in {out}" if stop.complete else
                f"after {s['iterations']} iterations; partial run in {out}" if s else "before the run started; "
                "nothing written")
        print(f"lab: {stop.reason} {done}", file=sys.stderr)
        return stop.code
    except KeyboardInterrupt as stop:  # once run_lesson had returned: its files are complete
        print(f"lab: interrupted after the run had ended; the complete run is in {out}", file=sys.stderr)
        return signals.exit_code(stop)
    except OutputError as err:
        kept = (out / "summary.json").exists()
        print(f"lab: {err}{'; partial run in ' + str(out) if kept else ''}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"lab: out of memory; partial run in {out} (use a smaller grid or fewer samples)", file=sys.stderr)
        return 1
    except (AlgorithmError, np.linalg.LinAlgError) as err:  # anything else is a bug and shows its traceback
        key = config.spec.remedy(err) if isinstance(err, AlgorithmError) else None
        where = f" (change {key})" if key else ""
        print(f"lab: the algorithm stopped: {str(err).rstrip('.')}{where}; partial run in {out}", file=sys.stderr)
        return 1
    finally:
        jobs.close()
    return 0


def _ran(args, lesson, overrides: dict, read: set[str], result, out) -> None:
    """What `lab run` says of a complete run: the settings it never read, then (unless --quiet) its summary."""
    unused = sorted(k for k in overrides if k not in read and k != "seed")
    if unused:  # said even with --quiet: a setting that did nothing is a mistake the teacher wants to see
        print(f"lab: note: {', '.join(unused)} did nothing in this run of {lesson.id} (its run never read "
              f"{'it' if len(unused) == 1 else 'them'}); the run is complete in {out}", file=sys.stderr)
    if not args.quiet:
        s = result.summary
        brief = {k: s[k] for k in ("lesson", "algorithm", "iterations", "converged", "evaluation", "wall_time_s")}
        print(json.dumps(brief, indent=2))
        print(f"summary:   {out / 'summary.json'}\nrecording: {s['recording']}  (open it with: rerun "
              f"{s['recording']})")


def cmd_grade(args) -> int:
    """`lab grade ASSIGNMENT SUBMISSIONS`: grade the class and print each student's total and where the grades and
    the report are."""
    from pathlib import Path

    from lab.grading.assignment import resolve_assignment
    from lab.grading.grade import grade
    from lab.spec.config import ConfigError

    signals.check()
    assignment = resolve_assignment(args.assignment)
    submissions = Path(args.submissions)
    if not submissions.is_dir():
        raise ConfigError(f"submissions: {submissions} is not a folder (one folder per student)")
    if args.jobs < 1:
        raise ConfigError(f"--jobs: at least 1 (got {args.jobs})")
    out = Path(args.out) if args.out else Path("runs") / f"grades-{assignment.id}"
    try:
        results = grade(assignment, submissions, out, args.jobs, args.executor, show_progress=not args.quiet)
    except KeyboardInterrupt as stop:
        print(f"lab: grading interrupted; the students graded so far are in {out}", file=sys.stderr)
        return signals.exit_code(stop)
    if not args.quiet:
        totals: dict[str, float] = {}
        for r in results:
            totals[r.student] = totals.get(r.student, 0.0) + r.points
        for student, total in totals.items():
            print(f"{student:30s} {total:6g} / {assignment.points:g}")
        print(f"grades: {out / 'grades.csv'}\nreport: {out / 'report.html'}")
    return 0


def cmd_assignments() -> int:
    """`lab assignments`: every assignment with its tasks and their points."""
    from lab.grading.assignment import all_assignments

    for a in all_assignments():
        tasks = ", ".join(f"{t.id} ({t.points:g})" for t in a.tasks)
        print(f"{a.number:02d}  {a.id:32s} {a.title}  [{tasks}]")
    return 0


def cmd_sweep(args) -> int:
    """`lab sweep LESSON --set key=v1,v2 …`: the cross product in parallel through the Python API (lab.sweep), one line
    per run, and the runs that did not run said on stderr (exit code 1)."""
    from lab.api import sweep, sweep_folder
    from lab.compute.sweep import parse_sweep
    from lab.lessons import resolve

    signals.check()
    lesson = resolve(args.lesson)
    axes = parse_sweep(args.set)
    out = sweep_folder(lesson.id, args.out, args.force)  # checked here, so that an interruption can name it
    try:  # the Python API's (lab/api.py)
        done = sweep(lesson.id, axes, seed=args.seed, out=out, force=True, workers=args.workers,
                     progress=not args.quiet, executor=args.executor)
    except KeyboardInterrupt as stop:
        print(f"lab: sweep interrupted; the runs so far are in {out}", file=sys.stderr)
        return signals.exit_code(stop)
    rows = done.rows
    if not args.quiet:
        keys = list(axes)
        for r in rows:
            settings = ", ".join(f"{k}={r.get(k)}" for k in keys)
            ret = r.get("return")
            shown = "–" if ret is None else f"{ret:.4g}"  # a run with no return (it stopped, or has no rollout)
            print(f"{settings:40s} return {shown:>10}  success {r.get('success')}  "
                  f"iterations {r.get('iterations')}{'  stopped: ' + r['stopped'] if r.get('stopped') else ''}")
        print(f"table: {out / 'sweep.csv'}\nplot:  {out / 'sweep.svg'}")
    failed = done.failed
    if failed:  # said even with --quiet: the exit code alone would not say which
        print(f"lab: {len(failed)} of {len(rows)} runs did not run (first: {failed[0].get('stopped') or 'no reason'}); "
              f"see the stopped column of {out / 'sweep.csv'}", file=sys.stderr)
    return 1 if failed else 0


def cmd_view(args) -> int:
    """Serve a recording to Rerun's web viewer and print the address that opens on it; Ctrl-C stops it."""
    import signal
    import socket
    import subprocess
    import time
    from pathlib import Path

    from lab.runs.recording import web_viewer
    from lab.spec.config import ConfigError

    path = Path(args.run)
    rrd = path / "run.rrd" if path.is_dir() else path
    if not rrd.is_file() or rrd.suffix != ".rrd":
        raise ConfigError(f"{args.run}: neither a run folder holding run.rrd nor an .rrd file")
    for name, port in (("--port", args.port), ("--grpc-port", args.grpc_port)):
        if not 1 <= port <= 65535:
            raise ConfigError(f"{name}: a port in 1…65535 (got {port})")
    try:
        process, url = web_viewer(rrd, args.port, args.grpc_port, args.host)
    except FileNotFoundError as err:
        print(f"lab: {err}", file=sys.stderr)
        return 1
    try:
        deadline = time.monotonic() + 30
        while process.poll() is None and time.monotonic() < deadline:
            try:
                socket.create_connection((args.host, args.port), timeout=0.5).close()
                break
            except OSError:
                time.sleep(0.1)
        if process.poll() is not None or time.monotonic() >= deadline:
            said = (process.stderr.read().decode(errors="replace") if process.poll() is not None else "").strip()
            last = said.splitlines()[-1][-300:] if said else "it did not answer within 30 s"
            print(f"lab: the Rerun viewer could not start ({last})", file=sys.stderr)
            return 1
        print(f"lab: serving {rrd} to Rerun's web viewer; open this address (Ctrl-C stops it):\n  {url}", flush=True)
        process.wait()
        return 0
    except KeyboardInterrupt as stop:
        return signals.exit_code(stop)
    finally:  # the `rerun` script runs the viewer as a child of its own: the whole process group goes
        for sig in (signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(process.pid, sig)
                process.wait(5)
                break
            except (ProcessLookupError, subprocess.TimeoutExpired):
                continue


def main(argv: list[str] | None = None) -> int:
    """The `lab` command: parse, run the subcommand and return its exit code. A bad value (a ConfigError, a bad
    output folder) is one line on stderr and exit code 2; a disk that fails the run, exit code 1; a stop signal is
    held while the command ends, and gives 130 (Ctrl-C) or 143 (SIGTERM)."""
    signals.install()
    codes: list[int] = []
    try:
        codes.append(_stopped_or_done(argv))
    except KeyboardInterrupt:  # landed as a command's own handling of a stop ended: `requested` has it
        pass
    while True:  # from here on a stop signal is only noted: it cannot cut the exit short
        try:
            signals.hold()
            break
        except KeyboardInterrupt:  # it landed as hold() was called
            pass
    if argv is None:  # the process itself (not a test calling main): it ends with this code
        signals.ignore()
    code = codes[0] if codes else None
    if signals.requested is not None and code not in (130, 143):
        # noted where nothing raised it (a library swallowed it, or it came while the command was ending)
        print("lab: interrupted as the command ended; what it wrote is complete", file=sys.stderr)
        code = signals.code_of(signals.requested)
    if signals.requested is not None:
        signals.clear_unhandled_mark()
    return code if code is not None else 0


def _stopped_or_done(argv: list[str] | None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt as err:  # before a command's own handling began (imports, parsing)
        print("lab: interrupted before the run started; nothing written", file=sys.stderr)
        return signals.exit_code(err)
    except BrokenPipeError:  # `lab lessons | head`
        return 0


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    from lab.common.files import BadOutput, OutputError
    from lab.compute.executor import ExecutorUnavailable
    from lab.spec.config import ConfigError

    try:
        if args.command == "serve":
            from lab.ui.serve import serve

            return serve(args)
        if args.command == "sweep":
            return cmd_sweep(args)
        if args.command == "grade":
            return cmd_grade(args)
        if args.command == "assignments":
            return cmd_assignments()
        if args.command == "view":
            return cmd_view(args)
        return cmd_lessons() if args.command == "lessons" else cmd_run(args)
    except (ConfigError, ExecutorUnavailable) as err:
        print(f"lab: {err}", file=sys.stderr)
        return 2
    except OutputError as err:  # a bad path is invalid input; a full or unwritable disk is not
        print(f"lab: {err}", file=sys.stderr)
        return 2 if isinstance(err, BadOutput) else 1


if __name__ == "__main__":
    sys.exit(main())
