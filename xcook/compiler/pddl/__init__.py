"""PDDL and HDDL input: parse, check, compile HDDL to the STC-AoG IR, validate plans."""

from __future__ import annotations

from xcook.compiler.pddl.parse import parse_pddl

__all__ = ["parse_pddl"]
