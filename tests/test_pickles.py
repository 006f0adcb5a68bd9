"""Trials pickles are read without running code from them (issue 11, item 1)."""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import pandas as pd
import pytest

from xcook.cli import main
from xcook.logs.overcooked.source import load_pickle, read_table

DATA = Path(__file__).parent / "data" / "overcooked"


class Touch:
    """A pickle of this runs ``os.system("touch FILE")`` when loaded by ``pickle.load``."""

    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self) -> tuple[object, tuple[str]]:
        return (os.system, (f"touch {self.target}",))


class Open:
    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (str(self.target), "w"))


@pytest.mark.parametrize("suffix", [".pickle", ".pkl"])
@pytest.mark.parametrize("make", [
    lambda t: Touch(t),  # the whole file is the payload
    lambda t: pd.DataFrame({"state": [Touch(t)], "layout": ["x"]}),  # hidden in an object column
    lambda t: Open(t),  # a builtin that is not a data constructor
])
def test_a_pickle_that_runs_code_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                            suffix: str, make: object) -> None:
    marker = tmp_path / "pwned"
    evil = tmp_path / f"evil{suffix}"
    evil.write_bytes(pickle.dumps(make(marker)))  # type: ignore[operator]
    assert main(["import", "overcooked", str(evil), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert not marker.exists(), "code from the pickle ran"
    assert f"{evil}: error: refused: the pickle calls" in err and "Traceback" not in err
    assert "convert the file to CSV" in err
    assert not (tmp_path / "out").exists()


def test_the_refusal_names_what_the_pickle_calls(tmp_path: Path) -> None:
    evil = tmp_path / "evil.pickle"
    evil.write_bytes(pickle.dumps(Touch(tmp_path / "x")))
    with pytest.raises(Exception, match=r"calls posix\.system|calls os\.system"):
        load_pickle(evil)


@pytest.mark.parametrize("protocol", [2, 4, 5])
def test_dataframes_of_trials_are_admitted(tmp_path: Path, protocol: int) -> None:
    """The public trials pickles (old pandas) and DataFrames pickled by today's pandas both load."""
    for name in ("train_2019_sample.pickle", "hh_2019_json_sample.pickle"):
        df = read_table(DATA / name)
        assert df.equals(pd.read_pickle(DATA / name))
    df = pd.read_csv(DATA / "hh_2020_sample.csv")
    p = tmp_path / "mine.pkl"
    with open(p, "wb") as f:
        pickle.dump(df, f, protocol=protocol)
    assert read_table(p).equals(df)


def test_a_pickle_of_something_else_is_refused_clearly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    p = tmp_path / "list.pickle"
    p.write_bytes(pickle.dumps([1, 2, 3]))
    assert main(["import", "overcooked", str(p), "--out", str(tmp_path / "o")]) == 1
    assert "holds a list, not a DataFrame" in capsys.readouterr().err
    p.write_bytes(b"\x80\x04garbage")
    assert main(["import", "overcooked", str(p), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert f"{p}: error: cannot read" in err and "Traceback" not in err
