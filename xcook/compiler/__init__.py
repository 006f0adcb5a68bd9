"""Spec compiler: .xcook / YAML specs -> STC-AoG IR."""

from xcook.compiler.pipeline import Compiled, compile_file, compile_spec, load_spec

__all__ = ["Compiled", "compile_file", "compile_spec", "load_spec"]
