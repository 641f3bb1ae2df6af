"""The documentation stands on its own: links resolve, quoted paths exist, nothing points out.

Checks README.md and docs/*.md (not docs/_incoming/, notes waiting to be folded in).
"""

from __future__ import annotations

import glob
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
INCOMING = ROOT / "docs" / "_incoming"
PAGES = [ROOT / "README.md"] + sorted(
    p for p in (ROOT / "docs").rglob("*.md") if INCOMING not in p.parents
)
IDS = [str(p.relative_to(ROOT)) for p in PAGES]

# Briefing files that live outside the repository: a page must state the facts instead.
OUTSIDE = re.compile(
    r"\.\./shared|shared/(reference|seeds)|\binterfaces\.md|\brobosimian\.md|pybullet-notes"
    r"|\bARCHITECTURE\.md|\bSTYLE\.md|\brstar\.md|adaptive-traversability\.md"
)
FENCE = re.compile(r"^(```|~~~).*?^\1", re.S | re.M)
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
CODE = re.compile(r"`([^`\n]+)`")
# A token in backticks is a repository path when it starts with a top-level folder or file.
REPO_PREFIXES = ("rstar_exec/", "vv/", "tests/", "benchmarks/", "sequences/", "docs/", ".ci/")
REPO_FILES = {"README.md", "LICENSE", "pyproject.toml", "constraints.txt"}


def _prose(text: str) -> str:
    return FENCE.sub("", text)


def _slug(heading: str) -> str:
    # GitHub's anchors: lower case, punctuation dropped, spaces to hyphens.
    text = heading.strip().lower().replace("`", "")
    return re.sub(r"\s", "-", re.sub(r"[^\w\- ]", "", text))


def _anchors(page: Path) -> set[str]:
    seen: dict[str, int] = {}
    out = set()
    for line in _prose(page.read_text()).splitlines():
        m = re.match(r"#{1,6}\s+(.*)", line)
        if m:
            slug = _slug(m.group(1))
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def test_there_are_docs() -> None:
    names = {p.name for p in PAGES}
    assert {"index.md", "architecture.md", "algorithms.md", "development.md"} <= names


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_relative_links_resolve_inside_the_repository(page: Path) -> None:
    for target in LINK.findall(_prose(page.read_text())):
        if re.match(r"[a-z]+:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        assert dest.exists(), f"{page.name}: broken link {target}"
        assert ROOT in dest.parents or dest == ROOT, f"{page.name}: {target} leaves the repo"
        if anchor and dest.suffix == ".md":
            assert anchor in _anchors(dest), f"{page.name}: no heading #{anchor} in {path}"


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_no_page_points_outside_the_repository(page: Path) -> None:
    hits = [m.group(0) for m in OUTSIDE.finditer(page.read_text())]
    assert not hits, f"{page.name} mentions files outside the repository: {hits}"


def _quoted_paths(text: str) -> list[str]:
    paths = []
    for span in CODE.findall(_prose(text)):
        for token in span.split():
            token = token.strip("()[],;:")
            if "<" in token or "{" in token or token.startswith("docs/_incoming"):
                continue  # a placeholder, or notes that come and go
            if token.startswith(REPO_PREFIXES) or token in REPO_FILES:
                paths.append(token)
    return paths


@pytest.mark.parametrize("page", PAGES, ids=IDS)
def test_every_quoted_repository_path_exists(page: Path) -> None:
    for token in _quoted_paths(page.read_text()):
        found = glob.glob(str(ROOT / token)) if "*" in token else (ROOT / token).exists()
        assert found, f"{page.name}: `{token}` does not exist in the repository"


def test_the_checks_can_fail() -> None:
    # The same rules on text with one of each mistake.
    briefing = "../" + "shared" + "/reference/x.md"  # split: no grep finds a real pointer
    bad = f"see `rstar_exec/no_such.py`, [x](nowhere.md) and {briefing}"
    assert _quoted_paths(bad) == ["rstar_exec/no_such.py"]
    assert not (ROOT / "rstar_exec/no_such.py").exists()
    assert LINK.findall(bad) == ["nowhere.md"]
    assert OUTSIDE.search(bad)
    assert _slug("R* defaults and sol budgets") == "r-defaults-and-sol-budgets"


def test_the_readme_quick_start_commands_are_the_ones_ci_and_users_run() -> None:
    readme = (ROOT / "README.md").read_text()
    setup = 'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]"'
    assert f"{setup} && rstar uplink sequences/sol-0001-drive.yaml --scenario slip-rope" in readme
    assert f"{setup} && pytest\n" in readme
    assert len(readme.splitlines()) < 220, (
        "the README keeps to the essentials; detail goes to docs/"
    )


def test_no_source_file_points_at_the_engineers_briefing() -> None:
    # Code, data and scripts too: comments cite docs/ pages, never paths outside the repo.
    strict = re.compile(r"\.\./shared|shared/(reference|seeds)")
    sources = [ROOT / "pyproject.toml", ROOT / ".ci" / "run"]
    for folder in ("rstar_exec", "vv", "tests", "benchmarks", "sequences"):
        sources += [p for p in (ROOT / folder).rglob("*") if p.suffix in {".py", ".yaml"}]
    me = Path(__file__).resolve()
    hits = [str(p.relative_to(ROOT)) for p in sources if p != me and strict.search(p.read_text())]
    assert not hits, f"files pointing outside the repository: {hits}"
