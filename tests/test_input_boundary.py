"""Regression tests of issue 11 (input boundary half): every bad input named there is refused with a located
message (``path:line:col: error: ...`` or ``path: error: ...``), exit 1, no traceback; bad command lines exit 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.diagnostics import XcookError

ROOT = Path(__file__).resolve().parent.parent
SALAD = ROOT / "specs" / "salad.xcook"
SALAD_YAML = ROOT / "specs" / "salad.yaml"
APPLE = ROOT / "specs" / "apple_juice.xcook"
PDDL = ROOT / "tests" / "data" / "pddl"
ROUTE_D, ROUTE_P = str(PDDL / "route-domain.hddl"), str(PDDL / "route-problem.hddl")


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    try:
        code = main(list(argv))
    except SystemExit as exit_:
        code = int(exit_.code or 0)
    got = capsys.readouterr()
    assert "Traceback" not in got.err
    return code, got.out, got.err


def bad(capsys: pytest.CaptureFixture[str], path: Path | str, *argv: str) -> str:
    """Run, expect exit 1 and a diagnostic starting with ``path:`` (a Path) or with ``path`` (a str, e.g.
    "file:2:1"); return stderr."""
    code, _, err = run(capsys, *argv)
    assert code == 1, err
    assert err.startswith(f"{path}:" if isinstance(path, Path) else path), err
    assert "error: " in err
    return err


def edit(tmp_path: Path, source: Path, name: str, old: str, new: str, count: int = 1) -> Path:
    text = source.read_text()
    assert old in text, old
    out = tmp_path / name
    out.write_text(text.replace(old, new, count))
    return out


def salad_schedule(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> tuple[Path, dict[str, object]]:
    code, out, _ = run(capsys, "plan", str(SALAD), "--json")
    assert code == 0
    plan_json = tmp_path / "plan.json"
    plan_json.write_text(out)
    return plan_json, json.loads(out)["dp"]["schedule"]


# -- item 6: HDDL plans must decompose the initial task network --------------------------------------
def test_empty_plan_of_an_hddl_problem_is_rejected(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "empty.plan"
    empty.write_text("")
    err = bad(capsys, empty, "validate", ROUTE_D, ROUTE_P, str(empty))
    assert "initial task network" in err and "empty" in err


def test_flat_plan_ignoring_the_htn_is_rejected(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    flat = tmp_path / "flat.plan"
    flat.write_text("(drive a b)\n")
    assert "IPC HDDL plan" in bad(capsys, flat, "validate", ROUTE_D, ROUTE_P, str(flat))
    hddl = tmp_path / "one.plan"
    hddl.write_text("==>\n1 drive a b\nroot 1\n<==\n")
    assert "do not match its subtasks" in bad(capsys, hddl, "validate", ROUTE_D, ROUTE_P, str(hddl))
    no_root = tmp_path / "noroot.plan"
    no_root.write_text("==>\nroot\n<==\n")
    assert "has 1 subtasks, the plan gives 0" in bad(capsys, no_root, "validate", ROUTE_D, ROUTE_P, str(no_root))
    code, out, _ = run(capsys, "validate", ROUTE_D, ROUTE_P, str(PDDL / "route-good.plan"))
    assert code == 0 and "valid HDDL plan" in out


def test_empty_pddl_plan_fails_the_goal(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    empty = tmp_path / "e.plan"
    empty.write_text("; nothing\n")
    domain, problem = str(PDDL / "move-domain.pddl"), PDDL / "move-problem.pddl"
    assert "the goal does not hold" in bad(capsys, problem, "validate", domain, str(problem), str(empty))
    no_goal = edit(tmp_path, problem, "nogoal.pddl", "\n  (:goal (and (at ball1 roomb))))", ")")
    assert "has no :goal" in bad(capsys, no_goal, "validate", domain, str(no_goal), str(empty))  # nothing to check


def test_plan_line_of_only_parentheses_is_a_located_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    plan = tmp_path / "p.plan"
    plan.write_text("==>\n()\nroot 0\n<==\n")
    assert "expected a plan line" in bad(capsys, f"{plan}:2:1", "validate", ROUTE_D, ROUTE_P, str(plan))


# -- item 7: invalid specs accepted -------------------------------------------------------------------
def test_two_start_cells_for_one_agent(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = edit(tmp_path, SALAD, "two.xcook", '"X h    r P"', '"X h  h r P"')
    assert "second start cell 'h'" in bad(capsys, spec, "check", str(spec))


def test_two_agents_with_one_start_symbol(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = edit(tmp_path, SALAD, "same.xcook", "(robot :start r", "(robot :start h")
    assert "both start at 'h'" in bad(capsys, spec, "check", str(spec))


@pytest.mark.parametrize("decl", ["object - lettuce", "agent - tool", "station - ingredient"])
def test_builtin_types_get_no_parent(decl: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    old = "(:types ingredient tool - object"
    spec = edit(tmp_path, SALAD, "types.xcook", old, f"{old} {decl}")
    assert "built-in type" in bad(capsys, spec, "check", str(spec))


def test_pddl_object_gets_no_parent(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    domain = edit(tmp_path, Path(ROUTE_D), "d.hddl", "(:types place)", "(:types place object - place)")
    assert "built-in type 'object'" in bad(capsys, f"{domain}:", "check", str(domain), ROUTE_P)


@pytest.mark.parametrize("value", ["yes", "on", "true", '"1.5"'])
def test_yaml_speed_must_be_a_number(value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = edit(tmp_path, SALAD_YAML, "s.yaml", "speed: 1.0", f"speed: {value}")
    assert "expected a number" in bad(capsys, spec, "check", str(spec))


def test_yaml_ordered_must_be_a_boolean(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = edit(tmp_path, SALAD_YAML, "o.yaml", "ordered: true", "ordered: yes")
    assert "valid boolean" in bad(capsys, spec, "check", str(spec))


def test_yaml_merge_override_is_accepted(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pick = ('    - name: pick\n      parameters: ["?a - agent", "?o - object", "?s - station"]\n'
            '      location: "?s"\n      duration: 1.0\n')
    place = ('    - name: place\n      parameters: ["?a - agent", "?o - object", "?s - station"]\n'
             '      location: "?s"\n      duration: 1.0\n')
    text = SALAD_YAML.read_text()
    assert pick in text and place in text
    text = text.replace(pick, '    - name: pick\n      <<: &hand\n        parameters: ["?a - agent", "?o - object", '
                        '"?s - station"]\n        location: "?s"\n        duration: 2.0\n      duration: 1.0\n')
    text = text.replace(place, "    - name: place\n      <<: *hand\n      duration: 1.0\n")
    spec = tmp_path / "merge.yaml"
    spec.write_text(text)
    code, out, err = run(capsys, "check", str(spec))
    assert code == 0, err
    code, merged, _ = run(capsys, "compile", str(spec))
    code, plain, _ = run(capsys, "compile", str(SALAD_YAML))
    assert json.loads(merged)["nodes"] == json.loads(plain)["nodes"]  # the override (1.0) won over the merged 2.0
    dup = tmp_path / "dup.yaml"
    dup.write_text(SALAD_YAML.read_text().replace("      duration: 1.5\n", "      duration: 1.5\n      duration: 2\n"))
    assert "duplicate key 'duration'" in bad(capsys, dup, "check", str(dup))


def _schedule_file(tmp_path: Path, schedule: dict[str, object], name: str, **changes: object) -> Path:
    path = tmp_path / name
    path.write_text(json.dumps({**schedule, **changes}))
    return path


@pytest.mark.parametrize(("changes", "message"), [
    ({"format": "xcook-schedule/99"}, "is not a format xcook reads"),
    ({"parse_graph": ["zz9", "??"]}, "not nodes of this spec's AoG"),
    ({"ticks_per_second": 0}, "ticks_per_second 0 is outside [1, 10000]"),
    ({"ticks_per_second": 2.5}, "ticks_per_second must be an integer"),
    ({"makespan": 1e300}, "makespan 1e+300 is outside [0, 1e+09]"),
    ({"makespan": -1}, "makespan -1 is outside"),
    ({"makespan": "soon"}, "makespan must be a number"),
    ({"solver": None}, "schedule.solver"),
])
def test_bad_schedules_are_refused(changes: dict[str, object], message: str, tmp_path: Path,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    _, schedule = salad_schedule(capsys, tmp_path)
    path = _schedule_file(tmp_path, schedule, "s.json", **changes)
    assert message in bad(capsys, path, "validate", str(SALAD), str(path))
    assert message in bad(capsys, path, "render", str(SALAD), "--view", "schedule", "--schedule", str(path),
                          "-o", str(tmp_path / "g.svg"))
    assert not (tmp_path / "g.svg").exists()


@pytest.mark.parametrize("text", ['{"makespan": NaN, "agents": {}}', '{"makespan": Infinity, "agents": {}}',
                                  "[" * 100_000 + "]" * 100_000, '{"makespan": 1' + "0" * 5000 + ', "agents": {}}'])
def test_schedules_with_nan_inf_huge_or_deep_json(text: str, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.json"
    path.write_text(text)
    bad(capsys, path, "validate", str(SALAD), str(path))


def test_slot_time_nan_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, schedule = salad_schedule(capsys, tmp_path)
    slots = schedule["agents"]
    assert isinstance(slots, dict)
    first = next(iter(slots.values()))[0]
    first["start"] = 123456.789  # a marker, replaced by NaN in the text
    text = json.dumps(schedule).replace('"start": 123456.789', '"start": NaN', 1)
    assert "NaN" in text
    path = tmp_path / "s.json"
    path.write_text(text)
    assert "NaN is not a JSON number" in bad(capsys, path, "validate", str(SALAD), str(path))


def test_render_refuses_a_schedule_of_another_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, schedule = salad_schedule(capsys, tmp_path)
    path = _schedule_file(tmp_path, schedule, "s.json")
    err = bad(capsys, path, "render", str(APPLE), "--view", "schedule", "--schedule", str(path), "-o",
              str(tmp_path / "g.svg"))
    assert "schedule of 'salad-two-agents', not of this spec's problem" in err
    assert "not of this spec" in bad(capsys, path, "validate", str(APPLE), str(path))


def test_render_accepts_plan_json_and_names_missing_fields(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    plan_json, schedule = salad_schedule(capsys, tmp_path)
    out = tmp_path / "g.svg"
    code, _, err = run(capsys, "render", str(SALAD), "--view", "schedule", "--schedule", str(plan_json), "-o", str(out))
    assert code == 0, err
    assert "<svg" in out.read_text()
    del schedule["makespan"]
    del schedule["solver"]
    path = _schedule_file(tmp_path, schedule, "s.json")
    err = bad(capsys, path, "render", str(SALAD), "--view", "schedule", "--schedule", str(path), "-o", str(out))
    assert "no schedule in this JSON document" in err
    schedule["makespan"] = 64.75
    path = _schedule_file(tmp_path, schedule, "s.json")
    err = bad(capsys, path, "render", str(SALAD), "--view", "schedule", "--schedule", str(path), "-o", str(out))
    assert "schedule.solver: Field required" in err


def write_params(tmp_path: Path, doc: str) -> Path:
    path = tmp_path / "p.json"
    path.write_text(doc)
    return path


@pytest.mark.parametrize(("doc", "message"), [
    ('{"tau": 5}', "tau: Input should be less than or equal to 1"),
    ('{"temperature": 0}', "temperature: Input should be greater than 0"),
    ('{"bogus": 1}', "unknown parameter 'bogus'"),
    ('{"by_layout": {"room": {"nope": 1}}}', "by_layout.room: 'nope' is not a real-valued parameter"),
    ('{"by_layout": {"room": {"temperature": -1}}}', "by_layout.room.temperature: Input should be greater than 0"),
    ('{"window": 1e300}', "window: Input should be less than or equal to 60"),
    ('{"samples": 2.5}', "samples: Input should be a valid integer"),
    ('{"samples": true}', "samples: Input should be a valid integer"),
    ('{"samples": 100000000}', "samples: Input should be less than or equal to 1000"),
    ('{"rrt_iterations": 100000000}', "rrt_iterations: Input should be less than or equal to 100000"),
    ('{"max_time": Infinity}', "Infinity is not a JSON number"),
    ('{"max_time": 1e300}', "max_time: Input should be less than or equal to 86400"),
    ('{"temperature": "0.3"}', "temperature: Input should be a valid number"),
    ("[1]", "parameters must be a JSON object"),
])
def test_bad_params_are_refused(doc: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_params(tmp_path, doc)
    assert message in bad(capsys, path, "run", str(SALAD), "--params", str(path), "--json")


def test_params_not_utf8(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "p.json"
    path.write_bytes(b'{"tau": 0.3}\n\xff')
    assert "not UTF-8" in bad(capsys, f"{path}:2:1", "run", str(SALAD), "--params", str(path))


def test_the_shipped_params_still_load() -> None:
    from xcook.runtime.params import load_params

    fitted = load_params(ROOT / "params" / "overcooked-2019-train.json")
    assert fitted.evidence == "progress" and fitted.by_layout


@pytest.mark.parametrize("argv", [
    ["fit", "--specs", "x", "--logs", "y", "--rounds", "-1"],
    ["plan", str(SALAD), "--workers", "-3"],
    ["plan", str(SALAD), "--time-limit", "nan"],
    ["plan", str(SALAD), "--time-limit", "inf"],
    ["plan", str(SALAD), "--time-limit", "0"],
    ["plan", str(SALAD), "--seed", "-1"],
    ["plan", str(SALAD), "--seed", str(2**63)],
    ["run", str(SALAD), "--seed", "-1"],
    ["replay", str(SALAD), "x.jsonl", "--seed", "-1"],
    ["render", str(SALAD), "-o", "x.svg", "--depth", "-2"],
    ["--max-input-mb", "0", "check", str(SALAD)],
])
def test_bad_numeric_options_are_command_line_errors(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, *argv)
    assert code == 2
    assert "error: argument" in err


# -- item 8: tracebacks --------------------------------------------------------------------------------
def test_yaml_nested_1000_deep(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "deep.yaml"
    spec.write_text(SALAD_YAML.read_text() + "extra: " + "[" * 1000 + "]" * 1000 + "\n")
    assert "nested deeper than 64 levels" in bad(capsys, spec, "check", str(spec))


def test_yaml_5000_digit_integer(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = edit(tmp_path, SALAD_YAML, "big.yaml", "speed: 1.0", "speed: " + "9" * 5000)
    err = bad(capsys, spec, "check", str(spec))
    assert "integer of 5000 digits is out of range" in err
    assert len(err) < 2000  # the quoted line is a window, not 5000 digits


@pytest.mark.parametrize("spec", [SALAD, SALAD_YAML])
@pytest.mark.parametrize("value", ["0.001", "1e20"])
def test_durations_under_one_tick_or_huge(spec: Path, value: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    old = ":duration 1.5" if spec.suffix == ".xcook" else "duration: 1.5"
    path = edit(tmp_path, spec, f"d{spec.suffix}", old, old.replace("1.5", value))
    assert "outside [0.01, 1e+06] s" in bad(capsys, path, "plan", str(path))


@pytest.mark.parametrize("spec", [SALAD, SALAD_YAML])
@pytest.mark.parametrize("value", ["1e-308", "1e9"])
def test_speeds_out_of_range(spec: Path, value: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    old = ":speed 1.0" if spec.suffix == ".xcook" else "speed: 1.0"
    path = edit(tmp_path, spec, f"s{spec.suffix}", old, old.replace("1.0", value))
    assert "cells per second" in bad(capsys, path, "plan", str(path))


def test_non_utf8_schedule(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.json"
    path.write_bytes(b'{"a":\n 1, "b": "\xc3\x28"}')
    err = bad(capsys, f"{path}:2:11", "render", str(SALAD), "--view", "schedule", "--schedule", str(path), "-o",
              str(tmp_path / "g.svg"))
    assert "not UTF-8 text: byte 0xc3" in err


def _cli(*argv: str, stdout: int | None = None, **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "xcook", *argv], stdout=stdout, stderr=subprocess.PIPE, text=True,
                          timeout=120, **kw)  # type: ignore[call-overload]


def test_stdout_full_or_closed_is_a_clear_error() -> None:
    with open("/dev/full", "w") as full:
        got = _cli("fmt", str(SALAD), stdout=full.fileno())
    assert got.returncode == 1
    assert got.stderr.strip() == "xcook: error: cannot write to standard output: No space left on device"
    closed = subprocess.run(f"{sys.executable} -m xcook fmt {SALAD} >&-", shell=True, stderr=subprocess.PIPE,
                            text=True, timeout=120)
    assert closed.returncode == 1
    assert "cannot write to standard output" in closed.stderr and "Traceback" not in closed.stderr


def test_data_fetch_dir_that_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "afile"
    f.write_text("x")
    assert "it is not a directory" in bad(capsys, f, "data", "fetch", "overcooked", "--dir", str(f))


# -- item 9: hangs -------------------------------------------------------------------------------------
def test_gantt_axis_is_bounded_for_any_makespan() -> None:
    from xcook.render.gantt import _tick_step

    for span in (0.05, 3, 64.75, 1e4, 1e9, 1e300):
        step = _tick_step(span)
        assert span / step <= 12 and step >= 0.1


def test_render_huge_makespan_refused_quickly(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, schedule = salad_schedule(capsys, tmp_path)
    path = _schedule_file(tmp_path, schedule, "s.json", makespan=1e300)
    assert "outside [0, 1e+09]" in bad(capsys, path, "render", str(SALAD), "--view", "schedule", "--schedule",
                                       str(path), "-o", str(tmp_path / "g.svg"))


# -- item 10: size limits and quoting -------------------------------------------------------------------
def test_oversized_spec_fails_fast_with_the_limit_and_the_flag(tmp_path: Path,
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.inputs import LIMITS

    spec = tmp_path / "big.xcook"
    spec.write_text("; " + "x" * (LIMITS["spec"] + 10) + "\n")
    err = bad(capsys, spec, "check", str(spec))
    assert "larger than the spec size limit of 1 MB" in err and "--max-input-mb" in err
    code, _, err = run(capsys, "--max-input-mb", "2", "check", str(spec))
    assert code == 1 and "size limit" not in err  # read, then refused for what it says


def test_size_limit_from_the_environment(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("XCOOK_MAX_INPUT_MB", "0.001")
    assert "size limit of 1048 bytes" in bad(capsys, SALAD, "check", str(SALAD))
    monkeypatch.setenv("XCOOK_MAX_INPUT_MB", "lots")
    code, _, err = run(capsys, "check", str(SALAD))
    assert code == 1 and "XCOOK_MAX_INPUT_MB" in err


def _limited(argv: list[str], megabytes: int = 1024) -> subprocess.CompletedProcess[str]:
    """Run xcook with its address space limited (a memory blow-up becomes a MemoryError, not a swap storm)."""
    code = (f"import resource, sys; resource.setrlimit(resource.RLIMIT_AS, ({megabytes << 20}, {megabytes << 20}));"
            f"from xcook.cli import main; sys.exit(main({argv!r}))")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def test_50_mb_inputs_fail_fast_in_bounded_memory(tmp_path: Path) -> None:
    spec, hddl = tmp_path / "big.xcook", tmp_path / "big.hddl"
    block = b"(define (domain d) (:predicates (p ?x)))\n" * 1000
    with spec.open("wb") as s, hddl.open("wb") as h:
        for _ in range(50 * (1 << 20) // len(block)):
            s.write(block)
            h.write(block)
    for path, argv in ((spec, ["check", str(spec)]), (hddl, ["check", str(hddl)]),
                       (hddl, ["validate", ROUTE_D, ROUTE_P, str(hddl)])):
        got = _limited(argv)
        assert got.returncode == 1, got.stderr[-2000:]
        assert got.stderr.startswith(f"{path}: error: the file is larger than the"), got.stderr[-2000:]


def test_random_hddl_syntax_error_fails_fast(tmp_path: Path) -> None:
    import random

    rng = random.Random(3)
    path = tmp_path / "rand.hddl"
    path.write_text("".join(rng.choices("ab() ;:-?\n\"x01", k=8 << 20)))
    got = _limited(["check", str(path)], 700)
    assert got.returncode == 1 and got.stderr.startswith(f"{path}:1:"), got.stderr[-2000:]


def test_diagnostics_quote_a_window_of_a_huge_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "long.hddl"
    path.write_text("(define (domain d) " + "x" * 500_000 + " \x01 )")
    err = bad(capsys, f"{path}:1:", "check", str(path))
    assert len(err) < 2000 and "..." in err


# -- item 11: messages -----------------------------------------------------------------------------------
def test_planner_errors_name_the_spec(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    spec = edit(tmp_path, SALAD, "needs.xcook", ":precondition (and (at ?l board)",
                ":precondition (and (on-plate ?l plate1) (at ?l board)")
    err = bad(capsys, spec, "plan", str(spec))
    assert "needs (on-plate lettuce1 plate1)" in err


def test_hddl_syntax_errors_do_not_leak_token_names(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "d.hddl"
    path.write_text("(define (domain d) (:predicates (p)) (:action a :parameters () :effect (p) (p)))")
    err = bad(capsys, f"{path}:1:", "check", str(path))
    assert "KEYWORD" not in err and "a :keyword" in err
    path.write_text("(define (domain d) (:predicates (p)) (:action a :parameters () :effect (:bogus)))")
    err = bad(capsys, f"{path}:1:", "check", str(path))
    assert "'exists'" in err and ":exists" not in err


def test_json_errors_put_the_path_first(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "s.json"
    path.write_text("{\n  oops")
    assert f"{path}:2:3: error: not JSON" in bad(capsys, path, "validate", str(SALAD), str(path))


def test_import_of_a_directory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = bad(capsys, tmp_path, "import", "overcooked", str(tmp_path), "--out", str(tmp_path / "o"))
    assert "is a directory" in err


def test_evaluate_looked_for_lists_each_name_once(tmp_path: Path) -> None:
    from types import SimpleNamespace

    from xcook.commands.evaluate import spec_for
    from xcook.diagnostics import XcookError

    header = SimpleNamespace(spec=None, layout=SimpleNamespace(name="room"), source=SimpleNamespace(layout="room"))
    with pytest.raises(XcookError) as info:
        spec_for(tmp_path, SimpleNamespace(path="x.jsonl", header=header))  # type: ignore[arg-type]
    message = str(info.value)
    assert message.startswith("x.jsonl: error: no spec for it") and "(looked for room.xcook)" in message


@pytest.mark.parametrize("kwargs", [{"time_limit": float("nan")}, {"time_limit": 0}, {"seed": -1},
                                    {"seed": 2**40}, {"workers": 0}])
def test_solver_options_are_checked_at_entry(kwargs: dict[str, float]) -> None:
    from xcook.diagnostics import XcookError
    from xcook.solvers import SolveOptions

    with pytest.raises(XcookError):
        SolveOptions(**kwargs)  # type: ignore[arg-type]


def test_hddl_nested_5000_deep_is_located(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = Path(ROUTE_D).read_text()
    deep = "(and " * 5000 + "(at ?from)" + ")" * 5000
    domain = tmp_path / "deep.hddl"
    domain.write_text(text.replace(":precondition (and", f":precondition (and {deep}", 1))
    err = bad(capsys, f"{domain}:17:", "check", str(domain), ROUTE_P)
    assert "nested too deeply" in err


def test_yaml_alias_bomb_is_refused_before_it_expands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    text = SALAD_YAML.read_text()
    first = "        - {id: t1, task: (prepare lettuce1)}\n"
    assert first in text
    text = text.replace(first, "        - &s {id: t1, task: (prepare lettuce1)}\n" + "        - *s\n" * 999, 1)
    text = text.replace("    - name: make-salad-with-plate\n", "    - &m\n      name: make-salad-with-plate\n", 1)
    text = text.replace("    # the Or node of the paper", "    - *m\n" * 1000 + "    # the Or node of the paper", 1)
    spec = tmp_path / "bomb.yaml"
    spec.write_text(text)  # 26 kB that stand for a million sub-tasks
    assert "expands to more than 500,000 values through its aliases" in bad(capsys, spec, "check", str(spec))


def test_a_path_without_dot_or_slash_still_comes_first(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "specs").mkdir()
    code, _, err = run(capsys, "evaluate", "--specs", "specs", "--logs", "logs")
    assert code == 1 and err.startswith("logs: error: no such folder or log"), err
    code, _, err = run(capsys, "import", "overcooked", "trials", "--out", "out")
    assert code == 1 and err.startswith("trials: error: "), err
    assert str(XcookError("--speed: 500 is outside 0.1-100")) == "error: --speed: 500 is outside 0.1-100"  # an option
