"""Helpers shared by CLI commands: JSON output, progress bars, option types that validate
values up front (docs/cli.md#error-contract: a bad value is an ``error:`` line and exit 2 before any
work)."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from assemblyzoo.errors import UsageError

T = TypeVar("T")


def add_json_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", metavar="PATH|-", default=None,
                        help="write the machine-readable result to PATH, or '-' for stdout")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no table")


def write_json(result: dict[str, Any], target: str | None) -> None:
    """Write ``result``, stamped with the package version and commit, as strict JSON (NaN as
    null) to ``target`` (a path, written atomically, or ``-`` for stdout); None: nothing."""
    from assemblyzoo.jsonio import dumps, write_json_file
    from assemblyzoo.provenance import stamp

    if target is None:
        return
    doc = stamp(result) if isinstance(result, dict) else result
    if target == "-":
        sys.stdout.write(dumps(doc) + "\n")
    else:
        write_json_file(target, doc)


def progress_enabled(args: argparse.Namespace) -> bool:
    """Signs of life unless ``--quiet``: a tqdm bar on a terminal, lines on stderr elsewhere
    (``assemblyzoo.progress``, docs/cli.md#progress)."""
    return not getattr(args, "quiet", False)


# -- option types: argparse turns an ArgumentTypeError into "error: argument --x: <message>"

def _number(text: str, kind: type) -> Any:
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected {'an integer' if kind is int else 'a number'}, got {text!r}") from None
    if kind is float and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def int_at_least(low: int, why: str = "") -> Callable[[str], int]:
    """An argparse type: an integer >= ``low`` (``why`` says what needs it)."""
    def parse(text: str) -> int:
        value = _number(text, int)
        if value < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}{why}, got {value}")
        return value

    parse.__name__ = f"int >= {low}"
    return parse


def int_in(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``low..high``."""
    def parse(text: str) -> int:
        value = _number(text, int)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in {low}..{high}, got {value}")
        return value

    parse.__name__ = f"int in {low}..{high}"
    return parse


def int_list_in(low: int, high: int) -> Callable[[str], list[int]]:
    """An argparse type: comma-separated integers, each in ``low..high`` (``"1,3,5"``)."""
    one = int_in(low, high)

    def parse(text: str) -> list[int]:
        values = [one(part.strip()) for part in text.split(",") if part.strip()]
        if not values:
            raise argparse.ArgumentTypeError(f"expected comma-separated integers in "
                                             f"{low}..{high}, got {text!r}")
        return values

    parse.__name__ = f"list of int in {low}..{high}"
    return parse


positive_int = int_at_least(1)
non_negative_int = int_at_least(0)


def seed_int(text: str) -> int:
    """An argparse type: a seed, an integer >= 0 (``np.random.default_rng`` takes no negative
    seed; the message names the option instead of numpy's text)."""
    value = _number(text, int)
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is an integer >= 0, got {value}")
    return value


def positive_float(text: str) -> float:
    """An argparse type: a finite number > 0."""
    value = _number(text, float)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {value:g}")
    return value


def non_negative_float(text: str) -> float:
    """An argparse type: a finite number >= 0."""
    value = _number(text, float)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value:g}")
    return value


def fraction(text: str) -> float:
    """An argparse type: a share in [0, 1]."""
    value = _number(text, float)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {value:g}")
    return value


def existing_file(text: str) -> str:
    """An argparse type: the path of an existing file (returned as given)."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder, not a file")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    return text


def existing_path(text: str) -> str:
    """An argparse type: an existing file or folder (returned as given)."""
    if not Path(text).exists():
        raise argparse.ArgumentTypeError(f"{text}: no such file or folder")
    return text


def profile_set(text: str) -> str:
    """An argparse type: a failure profile set of seed B (ch4-1..ch4-5, ch5-1, ch5-2)."""
    from assemblyzoo.envs.wing.failures import PROFILE_SETS

    if text not in PROFILE_SETS:
        raise argparse.ArgumentTypeError(f"unknown failure profile {text!r}; choose one of "
                                         f"{', '.join(PROFILE_SETS)}")
    return text


def profile_sets(text: str) -> list[str]:
    """An argparse type: comma-separated failure profile sets (``"ch4-1,ch4-2"``)."""
    values = [profile_set(part.strip()) for part in text.split(",") if part.strip()]
    if not values:
        raise argparse.ArgumentTypeError(f"expected comma-separated profile sets, got {text!r}")
    return values


# -- checks that involve several options or the environment

def refuse_option(option: str, why: str, hint: str | None = None) -> None:
    """An option that does not apply to the rest of the command is an error, never silently
    ignored (docs/cli.md#error-contract): ``error: <option> <why>``."""
    raise UsageError(f"{option} {why}", hint=hint)


def check_output_file(path: str | None, option: str = "--out", *, suffixes: tuple[str, ...] = (),
                      overwrite: bool = True) -> None:
    """Check an output file path before any work (docs/cli.md#error-contract): not a folder,
    its folder creatable, not inside another run's ``*.parts/`` folder (the resumable parts of
    ``dataset`` and ``train per-decision``), with one of ``suffixes`` when given, and absent
    unless ``overwrite``. ``None`` and ``-`` (stdout) pass. Nothing is created."""
    if path is None or path == "-":
        return
    p = Path(path)
    if p.is_dir():
        raise UsageError(f"{option} {path} is a folder, not a file")
    if suffixes and p.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {path}: expected a {' or '.join(suffixes)} file name")
    for parent in p.parents:
        if parent.name.endswith(".parts"):
            raise UsageError(f"{option} {path}: inside {parent}/, the finished parts of "
                             f"another run; write elsewhere")
        if parent.exists():
            if not parent.is_dir():
                raise UsageError(f"{option} {path}: {parent} is a file, not a folder")
            break
    if p.exists() and not overwrite:
        raise UsageError(f"{option} {path}: the file exists", hint="choose another path or "
                         "delete it")

def add_address_option(parser: argparse.ArgumentParser) -> None:
    """``--address``: the Ray cluster of ``--backend ray`` (one help text for every command)."""
    parser.add_argument("--address", default=None,
                        help="Ray cluster address (e.g. auto; needs --backend ray); default: "
                             "start a local one")


def check_backend_options(args: argparse.Namespace) -> None:
    """``--address`` names a Ray cluster: it needs ``--backend ray``."""
    if getattr(args, "address", None) is not None and getattr(args, "backend", "local") != "ray":
        raise UsageError("--address is for the ray backend",
                         hint="add --backend ray, or drop --address")


def open_backend(args: argparse.Namespace, workers: int | None) -> Any:
    """The backend of ``--backend``/``--address`` with ``workers``; a Ray cluster that cannot
    be reached, or Ray not installed, is a one-line :class:`UsageError`."""
    from assemblyzoo.training.backends import make_backend

    check_backend_options(args)
    try:
        return make_backend(args.backend, workers, args.address)  # type: ignore[arg-type]
    except ConnectionError as exc:
        raise UsageError(f"--address {args.address}: no Ray cluster there ({exc})",
                         hint="start one with 'ray start --head', or drop --address to start "
                              "a local one") from exc


def on_backend(args: argparse.Namespace, workers: int | None, fn: Callable[[Any], T]) -> T:
    """``fn(backend)`` on the backend of ``--backend``/``--address``, closed afterwards."""
    backend = open_backend(args, workers)
    try:
        return fn(backend)
    finally:
        backend.close()


def finish(args: argparse.Namespace, result: dict[str, Any],
           table: Callable[[dict[str, Any]], str]) -> int:
    """Write ``--json`` first (a printing problem never loses the result), then print
    ``table(result)`` unless ``--quiet`` or the JSON goes to stdout; exit status 0."""
    write_json(result, args.json)
    if not args.quiet and args.json != "-":
        print(table(result))
    return 0


def check_env_id(env_id: str) -> str:
    """A registered env: a Gymnasium id or an assemblyzoo PettingZoo module (with or without
    the ``assemblyzoo.envs.`` prefix)."""
    import gymnasium

    import assemblyzoo.envs  # noqa: F401  (registers the ids)
    from assemblyzoo.envs.registration import GYMNASIUM_ENVS, PETTINGZOO_ENVS

    short = env_id.removeprefix("assemblyzoo.envs.")
    if env_id in gymnasium.registry or f"assemblyzoo.envs.{short}" in PETTINGZOO_ENVS:
        return env_id
    known = [*GYMNASIUM_ENVS, *(m.removeprefix("assemblyzoo.envs.") for m in PETTINGZOO_ENVS)]
    raise UsageError(f"--env: unknown env {env_id!r}", hint=f"choose one of {', '.join(known)}")


def rung_arg(text: str) -> str:
    """argparse type of ``--rung``: a size-ladder rung (``S``, ``M``, ``L``, ``XL``) or a cell
    ``pairs=P[,density=D]`` -> the rung's name (docs/wing-cell.md#size-ladder)."""
    from assemblyzoo.envs.wing.ladder import parse_rung

    try:
        return parse_rung(text).name
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("--cell ")) from None
