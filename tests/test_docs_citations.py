"""Citations in the code point to files of the repository: docs/ pages and their sections."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(p for d in ("toolkit", "tasks", "scripts") for p in (ROOT / d).rglob("*.py"))
CITE = re.compile(r"docs/([\w\-]+\.md)(?:#([\w\-]+))?")


def anchors(page: Path) -> set[str]:
    """GitHub-style anchors of a Markdown page's headings."""
    out = set()
    for line in page.read_text(encoding="utf-8").splitlines():
        if line.startswith("#"):
            title = line.lstrip("#").strip().lower()
            out.add(re.sub(r"[^\w\- ]", "", title).replace(" ", "-"))
    return out


def test_every_cited_docs_page_and_section_exists():
    cited = 0
    for src in SOURCES:
        for page, anchor in CITE.findall(src.read_text(encoding="utf-8")):
            path = ROOT / "docs" / page
            assert path.is_file(), f"{src.relative_to(ROOT)} cites missing docs/{page}"
            if anchor:
                assert anchor in anchors(path), f"{src.relative_to(ROOT)}: no #{anchor} in {page}"
            cited += 1
    assert cited >= 2  # the pushing task cites the notes page


@pytest.mark.parametrize("area", ["toolkit", "tasks", "scripts"])
def test_the_code_cites_no_file_outside_the_repository(area):
    for src in sorted((ROOT / area).rglob("*.py")):
        assert "REFERENCE.md" not in src.read_text(encoding="utf-8"), src.relative_to(ROOT)
