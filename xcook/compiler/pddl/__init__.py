"""PDDL and HDDL input: parse, check, compile HDDL to the STC-AoG IR, validate plans."""

from __future__ import annotations

from xcook.compiler.pddl.parse import parse_pddl
from xcook.compiler.pddl.pipeline import Checked, compile_hddl, load

__all__ = ["Checked", "compile_hddl", "load", "parse_pddl"]
