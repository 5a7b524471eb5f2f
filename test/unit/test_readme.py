"""The README stays a front page that tells the truth about the package: small enough to read,
every launch file with every argument it declares, every node page linked, every relative link
resolving to a committed file, and no references a reader outside cannot look up."""

from __future__ import annotations

import pathlib
import re
import xml.etree.ElementTree as ET

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
README = REPO / "README.md"
MAX_BYTES = 12 * 1024

# Pages written when the README became a front page; the same rule holds for them.
MOVED_PAGES = ("doc/supervisor.md", "doc/evaluation.md", "doc/real_wam.md", "doc/testing.md")
ROUND_REFERENCE = re.compile(r"sessions? [0-9]+|issue [0-9]+", re.IGNORECASE)


def _text() -> str:
    return README.read_text(encoding="utf-8")


def _section(name: str) -> str:
    match = re.search(
        rf"^## {re.escape(name)}\n(.*?)(?=^## |\Z)", _text(), re.MULTILINE | re.DOTALL
    )
    assert match, f"README.md: no section '## {name}'"
    return match.group(1)


def _table_rows(section: str) -> dict:
    """First cell (backticks stripped) -> the whole row, for every body row of the tables."""
    rows = {}
    for line in section.splitlines():
        if not line.startswith("|") or set(line) <= set("|-: "):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0].strip("`")] = line
    return rows


def _declared_args(launch: pathlib.Path) -> list:
    """The arguments a launch file declares (top-level <arg> without value=), not those
    it passes on to the files it includes."""
    root = ET.parse(launch).getroot()
    return [a.get("name") for a in root.findall("arg") if a.get("value") is None]


def test_readme_fits_a_front_page():
    size = len(README.read_bytes())
    assert size <= MAX_BYTES, f"README.md: {size} bytes, more than {MAX_BYTES}"


@pytest.mark.parametrize("launch", sorted((REPO / "launch").glob("*.launch")), ids=lambda p: p.name)
def test_every_launch_file_and_argument_is_in_the_table(launch):
    rows = _table_rows(_section("Launch files"))
    assert launch.name in rows, f"README.md, Launch files: no row for {launch.name}"
    missing = [a for a in _declared_args(launch) if f"`{a}`" not in rows[launch.name]]
    assert not missing, f"README.md, Launch files, {launch.name}: arguments not listed: {missing}"


def test_every_node_page_is_linked():
    pages = sorted(p for p in (REPO / "doc" / "nodes").glob("*.md") if p.name != "README.md")
    text = _section("Nodes")
    missing = [p.name for p in pages if f"(doc/nodes/{p.name})" not in text]
    assert not missing, f"README.md, Nodes: node pages not linked: {missing}"


@pytest.mark.parametrize("page", ("README.md",) + MOVED_PAGES)
def test_relative_links_resolve(page):
    path = REPO / page
    broken = []
    for target in re.findall(r"\]\(([^)\s]+)\)", path.read_text(encoding="utf-8")):
        target = target.split("#", 1)[0]
        if not target or re.match(r"[a-z]+:", target):
            continue
        if not (path.parent / target).exists():
            broken.append(target)
    assert not broken, f"{page}: links to missing files: {broken}"


@pytest.mark.parametrize("page", ("README.md",) + MOVED_PAGES)
def test_no_development_round_references(page):
    text = (REPO / page).read_text(encoding="utf-8")
    found = sorted({m.group(0) for m in ROUND_REFERENCE.finditer(text)})
    assert not found, f"{page}: references a reader cannot look up: {found}"
