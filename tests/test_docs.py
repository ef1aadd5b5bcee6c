"""The docs: every relative link and image resolves, every #anchor names a heading, the README stays short.

Anchors follow GitHub's slug rule (lower case, punctuation dropped, each space a hyphen, "-1", "-2"
for repeats), which the docs site uses too (scripts/mkdocs_hooks.py). Pure text work: no ROS, no build.
"""

from __future__ import annotations

import re
from pathlib import Path
from urllib.parse import unquote

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
ROOT_PAGES = ("README.md", "CONTRIBUTING.md", "CHANGES.md")

FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,}).*?^ {0,3}\1[ \t]*$", re.M | re.S)
CODE_SPAN = re.compile(r"(`+)(?!`).*?(?<!`)\1(?!`)", re.S)
INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]"  # [text] or ![alt], one level of brackets inside
                         r"\(\s*<?([^()\s<>]*(?:\([^()\s]*\)[^()\s<>]*)*)>?"  # (target, balanced parentheses
                         r"(?:\s+(?:\"[^\"]*\"|'[^']*'))?\s*\)")  # and an optional "title")
REFERENCE = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$", re.M)
HTML_LINK = re.compile(r"<(?:a|img)\b[^>]*?\b(?:href|src)=[\"']([^\"']+)[\"']", re.I)
HEADING = re.compile(r"^ {0,3}(#{1,6})[ \t]+(.+?)(?:[ \t]+#+)?[ \t]*$", re.M)
SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")
RELATIVE_TIME = re.compile(r"\b(?:this|last|previous|earlier|next) session\b|\bthe one before\b", re.I)


def pages() -> list[Path]:
    return [ROOT / name for name in ROOT_PAGES] + sorted((ROOT / "docs").glob("*.md"))


def prose(text: str) -> str:
    """The text with fenced code blocks and code spans blanked out (links inside code are not links)."""
    text = FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    return CODE_SPAN.sub("", text)


def github_slug(text: str) -> str:
    return re.sub(r"[^\w\- ]", "", text.strip().lower()).replace(" ", "-")


def heading_text(markdown: str) -> str:
    """What a heading shows: code spans' content, link text, no emphasis markers."""
    text = re.sub(r"(`+)(.*?)\1", lambda m: m.group(2).strip(), markdown)
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = re.sub(r"<[^>]+>", "", text)
    return re.sub(r"(\*{1,3}|(?<!\w)_{1,3}|_{1,3}(?!\w))", "", text)


def anchors(path: Path) -> set[str]:
    """The anchors GitHub gives the headings of a Markdown file."""
    seen: dict[str, int] = {}
    found = set()
    for match in HEADING.finditer(FENCE.sub("", path.read_text())):
        slug = github_slug(heading_text(match.group(2)))
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def links(text: str) -> list[str]:
    body = prose(text)
    return [*INLINE_LINK.findall(body), *REFERENCE.findall(body), *HTML_LINK.findall(body)]


def broken_links(page: Path, root: Path = ROOT) -> list[str]:
    """Every relative link of ``page`` that does not resolve, as 'target: why'."""
    problems = []
    for target in links(page.read_text()):
        if SCHEME.match(target) or target.startswith("//"):
            continue  # a URL: not checked (no network in the suite)
        if target.startswith("/"):
            problems.append(f"{target}: absolute path (use a path relative to {page.name})")
            continue
        path_part, _, anchor = target.partition("#")
        resolved = (page.parent / unquote(path_part)).resolve() if path_part else page
        if not resolved.is_relative_to(root.resolve()):
            problems.append(f"{target}: outside the repository")
        elif not resolved.exists():
            problems.append(f"{target}: no such file")
        elif anchor:
            if resolved.suffix != ".md":
                problems.append(f"{target}: an anchor into a file that is not Markdown")
            elif unquote(anchor) not in anchors(resolved):
                problems.append(f"{target}: no heading with anchor #{anchor} in {resolved.relative_to(root)}")
    return problems


@pytest.mark.parametrize("page", pages(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page: Path):
    assert page.exists(), f"{page.relative_to(ROOT)} is missing"
    assert broken_links(page) == []


def test_a_broken_link_or_anchor_is_caught(tmp_path: Path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "other.md").write_text("# Other\n\n## Faults and `--resume`\n\n## Faults and `--resume`\n")
    page = tmp_path / "page.md"
    page.write_text(
        "# Page\n\n[ok](docs/other.md) [ok](docs/other.md#faults-and---resume-1) [ok](#page) "
        "![ok](docs/other.md) [url](https://example.org/x.md)\n"
        "[gone](docs/gone.md) ![gone](figures/gone.png) [bad anchor](docs/other.md#faults) [here](#nowhere)\n"
        "`[in code](nowhere.md)`\n\n```\n[in a block](nowhere.md)\n```\n"
        "[up](../outside.md) [abs](/docs/other.md)\n[ref]: docs/also-gone.md\n")
    problems = broken_links(page, root=tmp_path)
    assert [p.split(":")[0] for p in problems] == [
        "docs/gone.md", "figures/gone.png", "docs/other.md#faults", "#nowhere", "../outside.md", "/docs/other.md",
        "docs/also-gone.md"]


def test_slugs_follow_github():
    assert github_slug(heading_text("Q initialisation (`q_init`)")) == "q-initialisation-q_init"
    assert github_slug(heading_text("Who may answer (the run's secret and the tags)")) == \
        "who-may-answer-the-runs-secret-and-the-tags"
    assert github_slug(heading_text("adrl — Reinforcement Learning")) == "adrl--reinforcement-learning"
    assert github_slug(heading_text("No tile map can leave 8%")) == "no-tile-map-can-leave-8"


def test_the_readme_is_short_and_starts_with_the_two_commands():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 150
    first_block = re.search(r"```bash\n(.*?)```", readme, re.S)
    assert first_block and first_block.start() < 200, "the two commands come first"
    commands = [line.split("#")[0].strip() for line in first_block.group(1).splitlines()]
    assert commands == ["./adrl demo", "./scripts/test"]
    for tool in ("CPython 3.11", "cmake", "gcc/g++", "make", "iproute2"):
        assert tool in readme, f"the README's prerequisites name {tool}"


def test_figures_are_dated_not_relative():
    for page in pages():
        found = [m.group(0) for m in RELATIVE_TIME.finditer(page.read_text())]
        assert not found, f"{page.relative_to(ROOT)} dates a figure relatively ({found[0]!r}): give its date and commit"


def test_the_site_has_every_page():
    """mkdocs.yml's nav lists every page this test checks, and only existing ones (mkdocs build --strict would
    refuse either; this says so without building)."""
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    nav = {path for entry in config["nav"] for path in entry.values()}
    assert nav == {str(page.relative_to(ROOT)) for page in pages()}
    assert (ROOT / config["hooks"][0]).exists()
