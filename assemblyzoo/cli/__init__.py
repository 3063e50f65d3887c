"""The ``assemblyzoo`` console script (docs/cli.md).

Each command lives in its own module with ``configure(parser)`` and ``run(args) -> int``;
``COMMANDS`` maps command names to those modules; only the module of the command being run is
imported (``add_commands``), so that ``assemblyzoo --help`` and ``COMMAND --help`` stay fast
and light (a test builds the whole parser without pandas, gymnasium, torch, ray or mujoco).

The error contract lives here, in :func:`main`: an expected error (bad input, a missing or
malformed file, an unknown id, an invalid option value, a mismatched resume) prints
``error: <what, where>`` and at most one ``hint:`` line and exits 2; a check that fails
(:class:`~assemblyzoo.errors.CheckFailed`) exits 1; Ctrl-C exits 130 and says how to resume;
anything else is a bug and shows its traceback, as does every error with ``--debug``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Iterator, Sequence
from typing import NoReturn

from assemblyzoo import __version__
from assemblyzoo.errors import AssemblyZooError, CheckFailed, UsageError

#: name -> (module, one-line help). Add a command by adding a row and a module.
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("assemblyzoo.cli.run", "the main job on the embedded default"),
    "bench": ("assemblyzoo.cli.bench", "benchmarks that measure quality and speed"),
    "schedule": ("assemblyzoo.cli.schedule", "write a wing schedule file (JSON)"),
    "dataset": ("assemblyzoo.cli.dataset", "generate a dataset (Parquet)"),
    "evaluate": ("assemblyzoo.cli.evaluate", "a baseline policy on any env"),
    "train": ("assemblyzoo.cli.train", "fit a heuristic-selection policy (JSON)"),
    "render": ("assemblyzoo.cli.render", "pictures of the wing, chair and block cells (PNG, MP4)"),
    "plan": ("assemblyzoo.cli.plan", "seed A grasp plan of the chair or a block task (JSON)"),
    "verify": ("assemblyzoo.cli.verify", "3D collision monitor of an exported wing schedule"),
    "report": ("assemblyzoo.cli.report", "rebuild a main job's report with other benches' tables"),
}

#: optional extras (pyproject ``[project.optional-dependencies]``): top-level module -> extra
OPTIONAL_MODULES: dict[str, str] = {
    "ray": "distributed",
    "stable_baselines3": "rl",
    "sb3_contrib": "rl",
    "torch": "rl",
}

DEBUG_HELP = "show the full traceback of an error (for bug reports)"


class _Parser(argparse.ArgumentParser):
    """argparse with the contract's error format: ``error: ...`` and one hint line, no usage
    block. Subparsers are of the same class (``add_subparsers`` uses the parent's type)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {_one_line(message)}\nhint: see '{self.prog} --help'\n")


class _DefaultsFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``(default: X)`` after every option's help, except where there is nothing to say (no
    default, a flag that is off unless given)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.default is None or action.default is False:
            return action.help
        return super()._get_help_string(action)


def _subparsers(parser: argparse.ArgumentParser) -> Iterator[argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for child in dict.fromkeys(action.choices.values()):  # aliases: once each
                yield child
                yield from _subparsers(child)


def _command_words(argv: Sequence[str]) -> list[str]:
    """The words of ``argv`` that are not options (``bench spia`` of ``--debug bench spia
    --cases 3``): the command and, for a nested command, its sub-command."""
    return [a for a in argv if not a.startswith("-")]


def add_commands(parser: argparse.ArgumentParser, table: dict[str, tuple[str, str]],
                 dest: str, metavar: str, words: Sequence[str] | None) -> None:
    """One sub-parser per row of ``table`` (name -> (module, one-line help)), each with the
    default ``_<dest>_module``. Only the command that ``words`` names is configured (its module
    imported); the others keep their name and help, so that ``--help`` and parsing one command
    import nothing else. ``words`` None configures every command (tests, the docs). A module
    with a ``SUBCOMMANDS`` table (``bench``) gets its own sub-parsers the same way."""
    sub = parser.add_subparsers(dest=dest, metavar=metavar, required=dest != "command")
    for name, (module_name, help_text) in table.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(**{f"_{dest}_module": module_name})
        if words is not None and (not words or words[0] != name):
            continue
        module = importlib.import_module(module_name)
        rest = None if words is None else words[1:]
        if hasattr(module, "SUBCOMMANDS"):
            add_commands(p, module.SUBCOMMANDS, module.SUBCOMMAND_DEST, "NAME", rest)
        else:
            module.configure(p)


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The parser of every command; with ``argv``, only the command it names is configured
    (``add_commands``), which keeps ``assemblyzoo --help`` and ``COMMAND --help`` light."""
    parser: argparse.ArgumentParser = _Parser(
        prog="assemblyzoo",
        description="Multi-robot assembly cells: environments, planners and benchmarks.",
    )
    parser.add_argument("--version", action="version", version=f"assemblyzoo {__version__}")
    parser.add_argument("--debug", action="store_true", help=DEBUG_HELP)
    add_commands(parser, COMMANDS, "command", "COMMAND",
                 None if argv is None else _command_words(argv))
    for child in _subparsers(parser):
        # every command, nested ones (bench NAME, train WHAT) included, shows its defaults,
        # and takes --debug after the command name too (SUPPRESS: it never resets the global)
        child.formatter_class = _DefaultsFormatter
        if not any(isinstance(a, argparse._SubParsersAction) for a in child._actions):
            child.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                               help=DEBUG_HELP)
    return parser


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _message(exc: BaseException) -> str:
    """What went wrong, on one line, without the exception's class name where it adds
    nothing (``[Errno 2] No such file or directory: 'x'`` reads ``x: no such file...``)."""
    if isinstance(exc, OSError) and exc.filename is not None and exc.strerror:
        return _one_line(f"{exc.filename}: {exc.strerror[0].lower()}{exc.strerror[1:]}")
    if isinstance(exc, json.JSONDecodeError):
        return _one_line(f"invalid JSON: {exc}")
    text = _one_line(exc)
    if isinstance(exc, KeyError) or not text:
        return _one_line(f"{type(exc).__name__}: {text}")
    return text


def _missing_extra(exc: ImportError) -> str | None:
    """The extra that provides the module an ImportError is about, or None."""
    for err in (exc, exc.__cause__):
        if isinstance(err, ImportError):
            root = (err.name or "").partition(".")[0]
            if root in OPTIONAL_MODULES:
                return OPTIONAL_MODULES[root]
            for extra in set(OPTIONAL_MODULES.values()):
                if f"[{extra}]" in str(err):
                    return extra
    return None


def _fail(message: str, hint: str | None = None) -> None:
    message = _one_line(message)
    if not message.startswith("error:"):
        message = f"error: {message}"
    print(message, file=sys.stderr)
    if hint:
        print(f"hint: {_one_line(hint)}", file=sys.stderr)


#: errors a user can cause with a bad input: printed as ``error:`` lines, exit 2
EXPECTED_ERRORS: tuple[type[BaseException], ...] = (
    AssemblyZooError, ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError,
    PermissionError, FileExistsError, ConnectionError,
)


def interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` is Ctrl-C: a ``KeyboardInterrupt``, or an error raised because one
    arrived inside compiled code. A SIGINT that lands while a numba function returns makes the
    dispatcher raise ``SystemError: CPUDispatcher(...) returned a result with an exception
    set`` with the ``KeyboardInterrupt`` as its cause; any error whose cause or context chain
    holds one counts."""
    seen: set[int] = set()
    err: BaseException | None = exc
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False


def _interrupted(args: argparse.Namespace) -> int:
    """Ctrl-C: one line that says whether ``--resume`` continues; exit 130."""
    resume = " rerun the same command with --resume to continue" if hasattr(
        args, "resume") else ""
    print(f"interrupted;{resume}" if resume else "interrupted", file=sys.stderr)
    return 130


def run_command(args: argparse.Namespace) -> int:
    """Run the parsed command under the error contract (module docstring); returns the code.
    ``--json PATH`` is checked before the command does any work."""
    try:
        from assemblyzoo.cli.common import check_output_file

        check_output_file(getattr(args, "json", None), "--json")
    except UsageError as exc:
        _fail(_message(exc), exc.hint)
        return 2
    if getattr(args, "debug", False):
        return int(importlib.import_module(args._command_module).run(args) or 0)
    try:
        return int(importlib.import_module(args._command_module).run(args) or 0)
    except KeyboardInterrupt:
        return _interrupted(args)
    except CheckFailed as exc:
        _fail(_message(exc))
        return 1
    except SystemExit as exc:  # older code: SystemExit("message") is an expected error
        if exc.code is None or isinstance(exc.code, int):
            return int(exc.code or 0)
        _fail(str(exc.code))
        return 2
    except UsageError as exc:
        _fail(_message(exc), exc.hint)
        return 2
    except EXPECTED_ERRORS as exc:
        hint = None
        if isinstance(exc, ConnectionError) and getattr(args, "address", None) is not None:
            hint = "start one with 'ray start --head', or drop --address to start a local one"
        _fail(_message(exc), hint)
        return 2
    except SystemError as exc:
        if interrupted(exc):  # Ctrl-C inside compiled code (numba): see interrupted()
            return _interrupted(args)
        raise
    except ImportError as exc:
        extra = _missing_extra(exc)
        if extra is None:
            raise  # a broken install or a bug, not an optional extra
        _fail(f"the [{extra}] extra is not installed ({_message(exc)})",
              f"pip install 'assemblyzoo[{extra}]'")
        return 2


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the command; returns the exit code (2 for an option argparse
    refuses). ``--help`` and ``--version`` print and raise ``SystemExit(0)``, as argparse
    does."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:  # Ctrl-C while the parser imports the command's module is Ctrl-C too
        parser = build_parser(argv)
        args = parser.parse_args(argv)
    except SystemExit as exc:
        if exc.code in (0, None):
            raise
        return int(exc.code) if isinstance(exc.code, int) else 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    if args.command is None:
        parser.print_help()
        return 0
    return run_command(args)


__all__ = ["COMMANDS", "UsageError", "add_commands", "build_parser", "main", "run_command"]


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
