"""Writing output files: what was at the target is kept or replaced whole (issue 11, item 2)."""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.diagnostics import Kind, XcookError
from xcook.fileio import SUFFIX, AtomicFile, remove_stale, write_atomic

SPEC = Path(__file__).parent / "data" / "mini.xcook"


def leftovers(d: Path) -> list[str]:
    return sorted(p.name for p in d.iterdir() if p.name.endswith(SUFFIX))


def test_new_file_gets_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o027)
    try:
        write_atomic(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o640
    old = os.umask(0o022)
    try:
        write_atomic(tmp_path / "b.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "b.txt").stat().st_mode) == 0o644


def test_existing_file_keeps_its_mode(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    p.write_text("old")
    p.chmod(0o751)
    write_atomic(p, "new")
    assert p.read_text() == "new" and stat.S_IMODE(p.stat().st_mode) == 0o751
    assert leftovers(tmp_path) == []


def test_symlink_is_followed(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    write_atomic(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    dangling = tmp_path / "dangling.txt"
    dangling.symlink_to(tmp_path / "made.txt")
    write_atomic(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "made.txt").read_text() == "made"


def test_hard_links_are_kept(tmp_path: Path) -> None:
    a = tmp_path / "a.txt"
    a.write_text("old")
    b = tmp_path / "b.txt"
    os.link(a, b)
    write_atomic(a, "new content")
    assert b.read_text() == "new content" and os.stat(a).st_ino == os.stat(b).st_ino
    assert leftovers(tmp_path) == []


def test_dev_null_is_written_in_place() -> None:
    write_atomic("/dev/null", "anything")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_dev_full_is_a_clear_error_and_stays_a_device(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(XcookError) as err:
        write_atomic("/dev/full", "x" * 10000)
    assert err.value.kinds == [Kind.IO] and "No space left" in str(err.value)
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    assert main(["compile", str(SPEC), "-o", "/dev/full"]) == 1
    assert "/dev/full: error: cannot write: No space left on device" in capsys.readouterr().err
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_fifo_is_written_in_place(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    write_atomic(fifo, "through the pipe")
    reader.join(10)
    assert got == [b"through the pipe"] and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert leftovers(tmp_path) == []


def test_a_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(XcookError, match="is a directory"):
        write_atomic(tmp_path, "x")


def test_a_failed_write_leaves_the_old_content(tmp_path: Path) -> None:
    p = tmp_path / "a.txt"
    p.write_text("old")
    with pytest.raises(RuntimeError):
        with AtomicFile(p) as f:
            f.write(b"half")
            raise RuntimeError("boom")
    assert p.read_text() == "old" and leftovers(tmp_path) == []


def test_stale_temporary_files_of_dead_processes_are_removed(tmp_path: Path) -> None:
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = tmp_path / f".out.txt.{pid}.abcd1234{SUFFIX}"
    stale.write_text("left by a SIGKILL")
    mine = tmp_path / f".out.txt.{os.getppid()}.abcd1234{SUFFIX}"  # a live process: kept
    mine.write_text("in use")
    other = tmp_path / f".other.txt.{pid}.abcd1234{SUFFIX}"  # another target: not touched
    other.write_text("x")
    write_atomic(tmp_path / "out.txt", "new")
    assert not stale.exists() and mine.exists() and other.exists()
    assert remove_stale(tmp_path / "other.txt") == [other]


def test_sigterm_during_run_log_leaves_no_temporary_file(tmp_path: Path) -> None:
    """``run --log`` streams into a temporary file; SIGTERM removes it and the target is not made."""
    log = tmp_path / "ep.jsonl"
    code = textwrap.dedent(f"""
        import sys, time
        from xcook.fileio import remove_on_signals
        from xcook.logs import schema as L
        remove_on_signals()  # as the command line does
        h = L.Header(agents=[L.AgentInfo(name="a")], tick=0.1)
        with L.LogWriter({str(log)!r}, h) as w:
            w.write(L.Tick(tick=0, t=0.0, agents={{"a": L.AgentState(pos=(0.0, 0.0))}}))
            print("writing", flush=True)
            time.sleep(60)
    """)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stdout.readline().strip() == "writing"
    assert len(leftovers(tmp_path)) == 1
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(30) == -signal.SIGTERM
    assert leftovers(tmp_path) == [] and not log.exists()


def test_the_library_installs_no_signal_handler(tmp_path: Path) -> None:
    """Only the command line installs the handler: writing a file from a host process (a web server,
    a notebook) leaves its signals as they were."""
    code = textwrap.dedent(f"""
        import signal
        from xcook.fileio import write_atomic
        write_atomic({str(tmp_path / "out.txt")!r}, "x")
        print(signal.getsignal(signal.SIGTERM) == signal.SIG_DFL, signal.getsignal(signal.SIGHUP) == signal.SIG_DFL)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.split() == ["True", "True"] and (tmp_path / "out.txt").read_text() == "x"


def test_sigterm_of_the_run_command(tmp_path: Path) -> None:
    log = tmp_path / "run.jsonl"
    spec = Path(__file__).parents[1] / "specs" / "salad.xcook"
    proc = subprocess.Popen([sys.executable, "-m", "xcook", "run", str(spec), "--log", str(log)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not leftovers(tmp_path) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.001)
    seen = leftovers(tmp_path)
    proc.send_signal(signal.SIGTERM)
    assert seen and proc.wait(60) == -signal.SIGTERM  # killed while it was writing
    assert leftovers(tmp_path) == [] and not log.exists()


def test_fmt_in_place_keeps_links_and_mode(tmp_path: Path) -> None:
    spec = tmp_path / "mini.xcook"
    spec.write_text(SPEC.read_text())
    spec.chmod(0o664)
    other = tmp_path / "other-name.xcook"
    os.link(spec, other)
    link = tmp_path / "link.xcook"
    link.symlink_to(spec)
    assert main(["fmt", "-i", str(link)]) == 0
    assert link.is_symlink() and os.stat(spec).st_ino == os.stat(other).st_ino
    assert other.read_text() == spec.read_text() != SPEC.read_text()
    assert stat.S_IMODE(spec.stat().st_mode) == 0o664 and leftovers(tmp_path) == []
