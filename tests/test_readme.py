"""The README's examples are run: every `$ xcook ...` line of its console blocks, and its diagnostic."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

from xcook.cli import main

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


def console_commands() -> list[str]:
    blocks = re.findall(r"```console\n(.*?)```", README, flags=re.S)
    return [line[2:].strip() for block in blocks for line in block.splitlines() if line.startswith("$ ")]


def test_readme_has_examples() -> None:
    assert len(console_commands()) >= 5
    assert "make demo" in README and "make test" in README


@pytest.fixture(scope="module")
def build(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One build/ directory for all the README's commands: later examples use earlier outputs."""
    return tmp_path_factory.mktemp("readme")


@pytest.mark.parametrize("command", console_commands())
def test_readme_command(command: str, build: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    argv = shlex.split(command)
    assert argv[0] == "xcook"
    # run from the repository root, but write outputs into a temporary build/ directory
    argv = [str(build / a) if a.startswith("build/") else a for a in argv[1:]]
    monkeypatch.chdir(ROOT)
    assert main(argv) == 0
    for out in [a for a in argv if a.startswith(str(build))]:
        assert Path(out).stat().st_size > 0


def test_readme_diagnostic_is_what_xcook_prints(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    shown = re.search(r"```text\n(salad\.xcook:.*?)```", README, flags=re.S)
    assert shown is not None
    spec = (ROOT / "specs" / "salad.xcook").read_text().replace("(not (chopped ?l)))", "(not (chopd ?l)))")
    (tmp_path / "salad.xcook").write_text(spec)
    monkeypatch.chdir(tmp_path)
    assert main(["check", "salad.xcook"]) == 1
    assert capsys.readouterr().err.strip() == shown.group(1).strip()


def test_no_merge_conflict_is_left_in_the_documentation() -> None:
    """A merge's conflict markers left in README.md or docs/ (it happened once, in the command table)."""
    root = Path(__file__).resolve().parent.parent
    for path in [root / "README.md", *sorted((root / "docs").glob("*.md"))]:
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            assert not line.startswith(("<<<<<<< ", ">>>>>>> ")) and line != "=======", f"{path.name}:{n}"
