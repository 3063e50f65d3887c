"""The CLI's parsers are light (issue 24 item 6): building them imports no heavy stack, and
``COMMAND --help`` imports only that command's module."""

from __future__ import annotations

import json
import subprocess
import sys

from assemblyzoo.cli import COMMANDS

#: what ``assemblyzoo --help`` and every ``COMMAND --help`` must not import
HEAVY = ("pandas", "gymnasium", "torch", "ray", "mujoco", "numba", "sklearn", "scipy",
         "matplotlib", "pettingzoo", "ortools", "pyarrow", "stable_baselines3")


def _imported_after(code: str) -> list[str]:
    """The HEAVY modules in ``sys.modules`` after running ``code`` in a fresh interpreter."""
    probe = (f"import sys\n{code}\n"
             f"import json; print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, timeout=120)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_build_parser__every_command_configured_imports_no_heavy_stack() -> None:
    assert _imported_after("from assemblyzoo.cli import build_parser; build_parser()") == []


#: every ``--help`` a user can ask for: the top level, each command, the nested ones
HELPS: list[list[str]] = [[], *([c] for c in COMMANDS), ["bench", "spia"],
                          ["bench", "per-decision"], ["bench", "two-stage"],
                          ["train", "per-decision"], ["verify", "wing"]]


def test_help__of_every_command_imports_no_heavy_stack() -> None:
    """One fresh interpreter asks for every help in turn: what is loaded after all of them is
    the union of what each one loaded."""
    code = ("import contextlib, io\nfrom assemblyzoo.cli import main\n"
            f"for words in {HELPS!r}:\n"
            "    with contextlib.redirect_stdout(io.StringIO()):\n"
            "        try:\n"
            "            main([*words, '--help'])\n"
            "        except SystemExit as exc:\n"
            "            assert exc.code == 0, (words, exc.code)\n")
    assert _imported_after(code) == []


def test_build_parser__with_argv_configures_only_the_command_it_names(monkeypatch) -> None:
    import importlib

    from assemblyzoo.cli import build_parser

    loaded: list[str] = []
    real = importlib.import_module
    monkeypatch.setattr(importlib, "import_module",
                        lambda name, *a: loaded.append(name) or real(name, *a))
    build_parser(["--debug", "bench", "spia", "--cases", "3"])
    assert [m for m in loaded if m.startswith("assemblyzoo.cli.")] == [
        "assemblyzoo.cli.bench", "assemblyzoo.cli.benches.spia"]


def test_main__a_command_parsed_lazily_keeps_its_options_and_errors(capsys) -> None:
    from assemblyzoo.cli import main

    assert main(["bench", "spia", "--cases", "-3"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: argument --cases") and "hint:" in err
    assert main(["bench", "no-such-bench"]) == 2
    assert "invalid choice" in capsys.readouterr().err
