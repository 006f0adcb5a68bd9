"""What every front end shares: reading an input file within its size limit, and the compiled result."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from xcook.compiler import spec as S
from xcook.compiler.ir import AoG
from xcook.diagnostics import Diagnostic
from xcook.inputs import read_input


@dataclass
class Compiled:
    aog: AoG
    spec: S.Spec | None  # None for PDDL/HDDL input
    warnings: list[Diagnostic] = field(default_factory=list)


def read_text(path: str | Path, kind: str = "spec") -> str:
    """The text of an input file, within the size limit of its kind (see :mod:`xcook.inputs`)."""
    return read_input(path, kind)
