"""The test suite reads only what the repository ships: every corpus file has its origin and licence in
tests/corpus/SOURCES.md, and no test, benchmark or CI script names a folder outside the checkout."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT / "tests" / "corpus"


def _rows() -> list[str]:
    """The first column of SOURCES.md's table: a folder (ending in /) or a file, relative to the corpus."""
    text = (CORPUS / "SOURCES.md").read_text()
    return re.findall(r"^\| `([^`]+)` \|", text, re.M)


def test_every_corpus_file_has_a_source_row_and_every_row_exists() -> None:
    rows = _rows()
    assert len(rows) >= 10
    for row in rows:
        assert (CORPUS / row).exists(), row
    files = [p.relative_to(CORPUS).as_posix() for p in CORPUS.rglob("*") if p.is_file() and p.name != "SOURCES.md"]
    assert len(files) > 300
    unlisted = [f for f in files if not any(f == r or (r.endswith("/") and f.startswith(r)) for r in rows)]
    assert unlisted == []


def test_sources_name_the_repository_and_a_licence_for_every_row() -> None:
    for line in (CORPUS / "SOURCES.md").read_text().splitlines():
        if re.match(r"^\| `", line):
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert len(cells) == 4 and cells[2] and cells[3], line  # here, what, upstream, licence


def test_nothing_outside_the_checkout_is_read() -> None:
    outside = ["../" + "shared", "SHARED" + "_DATA", "/shared" + "/data", "/work" + "/"]
    scripts = [*ROOT.joinpath("tests").glob("*.py"), *ROOT.joinpath("benchmarks").glob("*.py"),
               *ROOT.joinpath(".ci").iterdir()]
    found = [(p.name, s) for p in scripts for s in outside if s in p.read_text()]
    assert found == []
