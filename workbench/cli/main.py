"""The ``workbench`` command line: the parser, logging, and one meaning per exit code.

Exit codes: 0 success; 1 a failure after work started (a run failed, its output could not be
measured, a file was damaged); 2 a refusal before anything ran (the scene, the sweep, the
command line or an input file was refused, a folder cannot be written; nothing was written);
130 interrupted (Ctrl-C). Every error is one line on stderr (``-v`` adds the traceback); with
``--json`` an error object is printed on stdout as well. A closed stdout (``| head``) changes
no exit code: what the reader no longer takes is dropped, quietly, and the command finishes
with the code its work earned (:class:`_Stdout`).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import traceback

from ..core.fields import Refusal
from .cg import register as register_cg
from .fit import register as register_fit
from .gsh import register as register_gsh
from .predict import register as register_predict
from .profiles import register as register_profiles
from .run import register as register_run
from .sweep import register as register_sweep

#: each capability registers its subcommands
COMMANDS = (register_run, register_sweep, register_fit, register_predict, register_profiles,
            register_cg, register_gsh)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # a bad command line is a refusal: exit 2, one line
        self.print_usage(sys.stderr)
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The ``workbench`` argument parser: ``-v``/``-q`` and every subcommand of :data:`COMMANDS` (a
    bad command line exits 2 with one line)."""
    p = _Parser(prog="workbench", description="Granular workbench: DEM runs of simple shear "
                "and tapping, coarse-graining, GSH and mu(I) fits, sweeps.")
    p.add_argument("-v", "--verbose", action="count", default=0,
                   help="more messages (-v: progress notes; -vv: debug; tracebacks on errors)")
    p.add_argument("-q", "--quiet", action="count", default=0,
                   help="fewer messages (only errors)")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for register in COMMANDS:
        register(sub)
    return p


def setup_logging(level: int) -> None:
    """``-q``: errors only; default: warnings (the engine's among them); ``-v``: info;
    ``-vv``: debug."""
    levels = {-1: logging.ERROR, 0: logging.WARNING, 1: logging.INFO}
    logger = logging.getLogger("workbench")
    logger.handlers.clear()
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("workbench: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(levels.get(max(-1, min(level, 2)), logging.DEBUG))
    logger.propagate = False


class _Stdout:
    """stdout that a reader closing the pipe early cannot fail: from the first
    ``BrokenPipeError`` on, output is dropped (file descriptor 1 goes to ``/dev/null``, so the
    flush at exit cannot fail either) and the command goes on to its own exit code."""

    def __init__(self, stream):
        self._stream = stream
        self.closed_pipe = False

    def _drop(self) -> None:
        self.closed_pipe = True
        try:
            fd = os.open(os.devnull, os.O_WRONLY)
            os.dup2(fd, self._stream.fileno())
            os.close(fd)
        except (OSError, ValueError, AttributeError):  # a stream without a descriptor
            pass

    def write(self, text: str) -> int:
        if not self.closed_pipe:
            try:
                return self._stream.write(text)
            except BrokenPipeError:
                self._drop()
        return len(text)

    def flush(self) -> None:
        if not self.closed_pipe:
            try:
                self._stream.flush()
            except BrokenPipeError:
                self._drop()

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _fail(args: argparse.Namespace, code: int, message: str) -> int:
    print(f"workbench: {message}", file=sys.stderr)
    if getattr(args, "json", False):
        print(json.dumps({"error": " ".join(ln.strip() for ln in message.splitlines()),
                          "message": message, "exit_code": code}, indent=2))
    return code


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``) and return its exit code (0, 1, 2 or
    130; see the module docstring); errors are printed, never raised. ``--max-output-gb`` sets
    ``$WORKBENCH_MAX_OUTPUT_GB`` for this command only."""
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # --help (0) or a refused command line (2, already printed)
        return int(exc.code or 0)
    setup_logging(args.verbose - args.quiet)
    bound = os.environ.get("WORKBENCH_MAX_OUTPUT_GB")
    if getattr(args, "max_output_gb", None):  # for this command only
        os.environ["WORKBENCH_MAX_OUTPUT_GB"] = repr(args.max_output_gb)
    stdout = sys.stdout
    sys.stdout = _Stdout(stdout)
    try:
        return _dispatch(args)
    finally:
        sys.stdout.flush()
        sys.stdout = stdout
        if bound is None:
            os.environ.pop("WORKBENCH_MAX_OUTPUT_GB", None)
        else:
            os.environ["WORKBENCH_MAX_OUTPUT_GB"] = bound


def _dispatch(args: argparse.Namespace) -> int:
    try:
        return args.func(args)
    except Refusal as exc:  # the input was refused: nothing ran
        return _fail(args, 2, str(exc))
    except KeyboardInterrupt as exc:
        done = getattr(exc, "summary", None)
        text = "interrupted"
        if done:
            text += (f": {done['jobs_finished']} of {done['jobs_total']} jobs finished, "
                     f"{done['jobs_interrupted']} interrupted, {done['jobs_not_started']} not "
                     "started; the same command runs what is left")
        return _fail(args, 130, text)
    except Exception as exc:
        from ..runner import RunError

        if args.verbose:
            traceback.print_exc()
        if isinstance(exc, RunError):
            return _fail(args, 1, f"run failed: {exc}")
        hint = "" if args.verbose else " (-v shows the traceback)"
        return _fail(args, 1, f"{type(exc).__name__}: {exc}{hint}")
