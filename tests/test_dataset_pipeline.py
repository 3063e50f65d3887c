"""The one SPIA dataset pipeline (issue 15 item 1): manifest first, resume refuses any
mismatch naming the parameter, bad parts recomputed and reported, stray files ignored, every
case exactly once, and the same file as a fresh run however the run was cut short."""

from __future__ import annotations

import functools
import json
import shutil

import pandas as pd
import pytest

from assemblyzoo import __version__
from assemblyzoo.errors import UsageError
from assemblyzoo.policies.features import required_columns
from assemblyzoo.training.backends import LocalBackend
from assemblyzoo.training.backends.dataset import (
    FORMAT,
    FORMAT_VERSION,
    PartIssue,
    generate_dataset,
    parts_folder,
)
from assemblyzoo.training.backends.parts import ResumeMismatchError
from assemblyzoo.training.datasets.spia_dataset import columns, generate
from tests.conftest import without_progress

CASES, CHUNK = 4, 2  # two parts
PART0, PART1 = "part-0000000-0000002.parquet", "part-0000002-0000004.parquet"
run = functools.partial(generate_dataset, "ch5-1", chunk=CHUNK)


class _Interrupt(Exception):
    pass


def _stop_after_one_chunk(cases: int) -> None:
    raise _Interrupt


@pytest.fixture(scope="module")
def fresh() -> pd.DataFrame:
    return run(CASES, 0)


def _interrupted(tmp_path, cases: int = CASES, seed: int = 0):
    out = tmp_path / "d.parquet"
    with pytest.raises(_Interrupt):
        run(cases, seed, out, progress=_stop_after_one_chunk)
    return out, parts_folder(out)


def test_interrupted_run__resume_gives_the_fresh_file_computing_only_the_rest(fresh, tmp_path):
    out, parts = _interrupted(tmp_path)
    assert not out.exists() and sorted(p.name for p in parts.glob("part-*.parquet")) == [PART0]
    seen, issues = [], []
    got = run(CASES, 0, out, LocalBackend(2), resume=True, progress=seen.append,
              on_issue=issues.append)
    assert seen == [2, 2] and issues == []  # the finished part resumed, one more computed
    pd.testing.assert_frame_equal(got, fresh)
    pd.testing.assert_frame_equal(pd.read_parquet(out), fresh)
    assert got["case"].tolist() == list(range(CASES)) and not parts.exists()


def test_manifest__written_first_with_parameters_versions_and_commit(tmp_path):
    out, parts = _interrupted(tmp_path)
    manifest = json.loads((parts / "manifest.json").read_text())
    assert manifest["format"] == FORMAT and manifest["format_version"] == FORMAT_VERSION
    assert manifest["package_version"] == __version__
    assert {k: manifest[k] for k in ("profile", "cases", "seed", "chunk", "cell")} == {
        "profile": "ch5-1", "cases": CASES, "seed": 0, "chunk": CHUNK, "cell": "mock"}
    assert "tool_layout" in manifest and "git_commit" in manifest  # None outside a checkout
    seen = []

    def check_manifest_exists(cases: int) -> None:
        seen.append((parts / "manifest.json").exists())
        raise _Interrupt

    shutil.rmtree(parts)
    with pytest.raises(_Interrupt):
        run(CASES, 0, out, progress=check_manifest_exists)
    assert seen == [True]


@pytest.mark.parametrize("change, named", [({"seed": 1}, "--seed is 1 here but 0"),
                                           ({"cases": 6}, "--cases is 6 here but 4"),
                                           ({"profile": "ch5-2"},
                                            "--profile is ch5-2 here but ch5-1")])
def test_resume__another_parameter_refuses_naming_it(tmp_path, change, named):
    out, parts = _interrupted(tmp_path)
    args = {"cases": CASES, "seed": 0, "profile": "ch5-1", **change}
    before = sorted(p.name for p in parts.iterdir())
    with pytest.raises(ResumeMismatchError) as err:
        generate_dataset(args["profile"], args["cases"], args["seed"], out, resume=True,
                         chunk=CHUNK)
    assert isinstance(err.value, UsageError)
    assert str(err.value) == (f"resume: {named} in {parts / 'manifest.json'}; "
                              f"use another --out or drop --resume")
    assert sorted(p.name for p in parts.iterdir()) == before  # nothing was touched


@pytest.mark.parametrize("key, value, named", [
    ("package_version", "0.0.1", f"package version is {__version__} here but 0.0.1"),
    ("format_version", 1, f"format version is {FORMAT_VERSION} here but 1")])
def test_resume__another_package_or_format_version_refuses_naming_it(tmp_path, key, value,
                                                                     named):
    out, parts = _interrupted(tmp_path)
    manifest = json.loads((parts / "manifest.json").read_text())
    (parts / "manifest.json").write_text(json.dumps({**manifest, key: value}))
    with pytest.raises(ResumeMismatchError, match=f"^resume: {named} in "):
        run(CASES, 0, out, resume=True)


def test_resume__an_unreadable_manifest_refuses(tmp_path):
    out, parts = _interrupted(tmp_path)
    (parts / "manifest.json").write_text('{"seed": ')
    with pytest.raises(ResumeMismatchError, match="is not a readable manifest"):
        run(CASES, 0, out, resume=True)


def test_resume__a_truncated_part_is_recomputed_and_reported(fresh, tmp_path):
    out, parts = _interrupted(tmp_path)
    cut = parts / PART0
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    issues: list[PartIssue] = []
    got = run(CASES, 0, out, resume=True, on_issue=issues.append)
    assert [(i.path, i.recomputed) for i in issues] == [(cut, True)]
    assert "truncated" in str(issues[0]) and str(issues[0]).startswith(f"recomputed {cut} (")
    pd.testing.assert_frame_equal(got, fresh)
    pd.testing.assert_frame_equal(pd.read_parquet(out), fresh)


def test_resume__a_part_without_checksum_is_recomputed(fresh, tmp_path):
    out, parts = _interrupted(tmp_path)
    (parts / (PART0 + ".sha256")).unlink()
    issues: list[PartIssue] = []
    pd.testing.assert_frame_equal(run(CASES, 0, out, resume=True, on_issue=issues.append),
                                  fresh)
    assert [i.path.name for i in issues] == [PART0] and "checksum missing" in issues[0].why


def test_resume__a_part_of_another_run_is_recomputed_naming_the_difference(fresh, tmp_path):
    out, parts = _interrupted(tmp_path)
    _, other = _interrupted(tmp_path / "other", seed=7)
    for name in (PART0, PART0 + ".sha256"):  # intact, checksum and all, under this run's name
        shutil.copy(other / name, parts / name)
    issues: list[PartIssue] = []
    got = run(CASES, 0, out, resume=True, on_issue=issues.append)
    assert [(i.path.name, i.recomputed) for i in issues] == [(PART0, True)]
    assert issues[0].why == "another run's: seed 7, not 0"
    pd.testing.assert_frame_equal(got, fresh)


def test_resume__stray_files_are_reported_ignored_and_kept(fresh, tmp_path):
    out, parts = _interrupted(tmp_path)
    (parts / "notes.txt").write_text("mine")
    (parts / "part-0000000-0000003.parquet").write_bytes(b"not this grid")
    (parts / (PART1 + ".tmp")).write_bytes(b"a write cut short")  # ours: removed silently
    issues: list[PartIssue] = []
    got = run(CASES, 0, out, resume=True, on_issue=issues.append)
    assert [(i.path.name, i.recomputed, i.why) for i in issues] == [
        ("notes.txt", False, "not a part of this run"),
        ("part-0000000-0000003.parquet", False, "not a chunk of this run's grid")]
    pd.testing.assert_frame_equal(got, fresh)
    assert sorted(p.name for p in parts.iterdir()) == [  # only the strays are left
        "notes.txt", "part-0000000-0000003.parquet"]


def test_generate__is_the_pipeline_with_the_column_contract(fresh, tmp_path, monkeypatch):
    from assemblyzoo.training.datasets import spia_dataset

    monkeypatch.setattr(spia_dataset, "CHUNK", CHUNK)
    out = tmp_path / "g.parquet"
    pd.testing.assert_frame_equal(generate("ch5-1", CASES, 0, out, workers=2), fresh)
    assert list(fresh.columns) == columns()
    assert [c for c in columns() if c in set(required_columns())] == required_columns()
    assert len([c for c in columns() if c.startswith("eff_")]) == 32


def _cli(*argv: str) -> int:
    from assemblyzoo.cli import main

    return main(["dataset", "spia", *argv])


def _outcome(capsys, *argv: str) -> tuple[int, str]:
    """(exit code, message): a ``UsageError`` that ``cli.main`` does not catch (yet) counts as
    exit 2 with its message; one it turns into ``error: ...`` is read back from stderr."""
    try:
        rc = _cli(*argv)
    except UsageError as exc:
        return 2, str(exc)
    except SystemExit as exc:
        code = exc.code
        return (code, "") if isinstance(code, int) else (2, str(code))
    return rc, without_progress(capsys.readouterr().err)


@pytest.fixture
def small_chunks(monkeypatch):
    """The CLI's pipeline with chunks of 2 cases."""
    import assemblyzoo.training.backends.dataset as ds

    monkeypatch.setattr(ds, "generate_dataset", functools.partial(ds.generate_dataset,
                                                                  chunk=CHUNK))
    return ds


def test_cli__ctrl_c_exits_130_saying_how_to_resume_then_resume_warns_and_finishes(
        fresh, small_chunks, tmp_path, monkeypatch, capsys):
    real = small_chunks._chunk

    def interrupt_second(args, *rest):
        if args[2] == 2:
            raise KeyboardInterrupt
        return real(args, *rest)

    out = tmp_path / "c.parquet"
    monkeypatch.setattr(small_chunks, "_chunk", interrupt_second)
    assert _cli("--cases", "4", "--out", str(out), "--quiet") == 130
    parts = parts_folder(out)
    assert capsys.readouterr().err.strip() == (
        f"interrupted: 2 of 4 cases done in {parts}; rerun the same command with --resume")
    monkeypatch.setattr(small_chunks, "_chunk", real)
    (parts / PART0).write_bytes(b"garbage")
    assert _cli("--cases", "4", "--out", str(out), "--resume", "--workers", "2") == 0
    err = without_progress(capsys.readouterr().err)
    assert err.startswith(f"warning: recomputed {parts / PART0} (checksum missing or wrong")
    pd.testing.assert_frame_equal(pd.read_parquet(out), fresh)


def test_cli__mismatched_resume_is_a_usage_error(small_chunks, tmp_path, capsys):
    out, parts = _interrupted(tmp_path)
    rc, message = _outcome(capsys, "--cases", "4", "--seed", "3", "--out", str(out),
                           "--resume")
    assert rc == 2 and f"resume: --seed is 3 here but 0 in {parts / 'manifest.json'}" in message
    assert len(message.strip().splitlines()) == 1


@pytest.mark.parametrize("bad, named", [(("--workers", "0"), "--workers: must be >= 1"),
                                        (("--cases", "0"), "--cases: must be >= 1"),
                                        (("--address", "auto"), "--address is for the ray"),
                                        (("--out", "."), "--out . is a folder")])
def test_cli__bad_options_are_usage_errors(tmp_path, capsys, bad, named):
    rc, message = _outcome(capsys, "--out", str(tmp_path / "x.parquet"), *bad)
    assert rc == 2 and named in message.strip().splitlines()[0]  # then a hint line, maybe
