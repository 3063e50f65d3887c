"""The project's own docs/ and the citations of it (docs/README.md): no citation of a design
note outside the repository, every cited page and section exists, every link resolves.

Pure file reading: the repository's text files are read once per test session."""

from __future__ import annotations

import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: folders that are not the repository's own text (git-ignored build outputs and caches)
SKIP_DIRS = {".git", ".venv", "build", "runs", "__pycache__", ".pytest_cache", ".ruff_cache",
             ".mypy_cache", ".hypothesis", "node_modules"}
TEXT_SUFFIXES = {".py", ".md", ".toml", ".json", ".txt", ".xml", ".cfg", ".ini", ".yml",
                 ".yaml", ".sh"}
TEXT_NAMES = {"Makefile"}

#: citations of the outside design note (built from pieces so that this file does not
#: match itself)
OUTSIDE = re.compile("|".join((
    "DESIGN" + r"\s*§",            # the note's sections, also split over a line break
    r"\.\." + "/shared",           # a relative path out of the repository
    "shared/" + "DESIGN",
    "DESIGN" + r"\.md",
)))
#: a citation of a docs page from code: docs/<page>.md, optionally #anchor
CITATION = re.compile(r"(?<![\w./-])docs/([A-Za-z0-9_-]+\.md)(#[A-Za-z0-9_-]+)?")
#: a Markdown link [text](target); images too
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
HEADING = re.compile(r"^(#{1,6})\s+(.+?)\s*#*\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")


def _is_text(path: Path) -> bool:
    if path.name in TEXT_NAMES or path.suffix in TEXT_SUFFIXES:
        return True
    return path.parent.name == ".ci"  # the CI scripts have no suffix


@functools.cache
def repo_text_files() -> tuple[Path, ...]:
    """The repository's own text files (what git tracks, less the ignored outputs)."""
    out = []
    stack = [ROOT]
    while stack:
        folder = stack.pop()
        for path in sorted(folder.iterdir()):
            if path.is_dir():
                if path.name not in SKIP_DIRS and not path.name.endswith(".egg-info"):
                    stack.append(path)
            elif path.is_file() and _is_text(path):
                out.append(path)
    return tuple(out)


@functools.cache
def read(path: Path) -> str:
    return path.read_text(encoding="utf-8", errors="replace")


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: inline code marks and links reduced to their
    text, lowercase, punctuation dropped (letters, digits, '-', '_' and spaces kept), each
    space a '-'."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)
    text = text.replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


@functools.cache
def anchors(page: Path) -> frozenset[str]:
    """The anchors of ``page``'s headings (outside code blocks), with GitHub's ``-1``, ``-2``
    suffixes for repeated ones."""
    seen: dict[str, int] = {}
    found = set()
    in_code = False
    for line in read(page).splitlines():
        if FENCE.match(line):
            in_code = not in_code
            continue
        m = None if in_code else HEADING.match(line)
        if m:
            base = slug(m.group(2))
            n = seen.get(base, 0)
            seen[base] = n + 1
            found.add(base if n == 0 else f"{base}-{n}")
    return frozenset(found)


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def test_slug__follows_github() -> None:
    assert slug("Separation") == "separation"
    assert slug("Work counts and budgets") == "work-counts-and-budgets"
    assert slug("IRB-120") == "irb-120"
    assert slug("Alg. 1 (seed A)") == "alg-1-seed-a"
    assert slug("`wing_auction_v0`: the env") == "wing_auction_v0-the-env"


def test_the_walk__finds_the_repository_and_skips_build_outputs() -> None:
    names = {rel(p) for p in repo_text_files()}
    assert {"README.md", "Makefile", "pyproject.toml", "docs/README.md",
            "tests/test_docs.py", "assemblyzoo/cli/__init__.py"} <= names
    assert not any(n.split("/")[0] in SKIP_DIRS or ".egg-info" in n for n in names)


def test_no_file_cites_the_outside_design_note() -> None:
    hits = []
    for path in repo_text_files():
        for m in OUTSIDE.finditer(read(path)):
            line = read(path).count("\n", 0, m.start()) + 1
            hits.append(f"{rel(path)}:{line}: {m.group(0)!r}")
    assert not hits, "cite docs/ instead:\n" + "\n".join(hits)


def test_the_outside_patterns__match_what_they_should() -> None:
    design = "DESIGN"
    for text in (f"({design} §3)", f"{design}\n§4", f"see ../{'shared'}/x.md",
                 f"shared/{design}.md"):
        assert OUTSIDE.search(text), text
    assert not OUTSIDE.search("the design of docs/architecture.md")


def citations() -> list[tuple[str, int, str, str]]:
    """(file, line, page, anchor or '') of every docs/<page>.md citation outside docs/."""
    out = []
    for path in repo_text_files():
        if path.is_relative_to(DOCS):
            continue
        text = read(path)
        for m in CITATION.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            out.append((rel(path), line, m.group(1), (m.group(2) or "")[1:]))
    return out


def test_the_code_cites_the_docs() -> None:
    found = citations()
    cited = {page for _, _, page, _ in found}
    # the README points at the index; the code cites the pages, some with a section
    assert any(f == "README.md" and page == "README.md" for f, _, page, _ in found)
    assert {"architecture.md", "wing-cell.md", "chair-cell.md", "scenes.md", "envs.md",
            "cli.md", "formats.md"} <= cited
    assert any(anchor for *_, anchor in found)


def test_every_cited_page_and_section_exists() -> None:
    problems = []
    for file, line, page, anchor in citations():
        target = DOCS / page
        if not target.is_file():
            problems.append(f"{file}:{line}: docs/{page} does not exist")
        elif anchor and anchor not in anchors(target):
            problems.append(f"{file}:{line}: docs/{page} has no heading for #{anchor}")
    assert not problems, "\n".join(problems)


def doc_pages() -> list[Path]:
    return sorted(DOCS.glob("*.md"))


def test_the_docs_pages_exist() -> None:
    names = {p.name for p in doc_pages()}
    assert {"README.md", "architecture.md", "wing-cell.md", "chair-cell.md", "scenes.md",
            "decisions.md", "formats.md", "envs.md", "cli.md"} <= names
    index = read(DOCS / "README.md")
    for name in names - {"README.md"}:
        assert f"({name})" in index, f"docs/README.md does not list {name}"


@pytest.mark.parametrize("page", doc_pages(), ids=lambda p: p.name)
def test_every_relative_link_in_the_docs_resolves(page: Path) -> None:
    problems = []
    text = read(page)
    for m in LINK.finditer(text):
        target = m.group(1)
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        line = text.count("\n", 0, m.start()) + 1
        path_part, _, anchor = target.partition("#")
        dest = (page.parent / path_part).resolve() if path_part else page
        if not dest.exists():
            problems.append(f"{page.name}:{line}: {target} does not exist")
        elif not dest.is_relative_to(ROOT):
            problems.append(f"{page.name}:{line}: {target} leaves the repository")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            problems.append(f"{page.name}:{line}: {target}: no heading for #{anchor}")
    assert not problems, "\n".join(problems)
