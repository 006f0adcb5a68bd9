"""The study page in a real browser: Playwright drives Debian's Chromium (headless) against a real
``xcook serve --study`` process. A participant arriving from Prolific goes through consent,
instructions, the quiz (wrong once, then right), the training, the example explanation, the main
task (where the robot explains) and the survey with its checks, and ends on the completion code
and the redirect; the export carries its Prolific id. Another, on a 390 x 844 touch screen, plays
with the on-screen pad; a study that needs a keyboard tells a phone so before the consent; an MTurk
worker's last page posts the assignment back to MTurk (externalSubmit).
Screenshots of every phase at 1280 x 800 and 390 x 844 go to build/screens/."""

from __future__ import annotations

import csv
import io
import json
import re
import shutil
import subprocess
import sys
import time
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.server_bot import Bot
from tests.test_server_process import _free_port

pytestmark = pytest.mark.slow  # a server process (and a browser)

ROOT = Path(__file__).resolve().parent.parent
SALAD = str(ROOT / "specs" / "salad.xcook")
SHOTS = ROOT / "build" / "screens"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
KEYS = {"up": "ArrowUp", "down": "ArrowDown", "left": "ArrowLeft", "right": "ArrowRight"}
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
STUDY = """
title: Cooking with a robot (test)
consent:
  text: You cook in a small kitchen with a robot.
  researcher: "Researcher: A. Example (a@uni.example)."
  ethics: "Ethics reference EX-1."
conditions: {heuristic: 1}
tries: 2
time_limit: 14
keyboard_required: %(keyboard)s
quiz:
  attempts: 2
  questions:
    - id: act
      text: How do you work at a station?
      options: [Click it, Face it and press space]
      answer: Face it and press space
survey:
  - {id: helpful, text: The explanations were helpful., conditions: [heuristic]}
  - {id: efficient, text: We worked together efficiently.}
  - {id: age, text: Age, kind: number, low: 18, high: 120, required: false}
attention: {text: Please choose 2 here., answer: 2}
manipulation: {text: "Did the robot explain what it expected?", options: ["yes", "no"], expected: {heuristic: "yes"}}
platform:
  name: prolific
  completion_code: DONE1234
  no_consent_code: NOCONSENT
  redirect: "https://app.prolific.com/submissions/complete?cc={code}"
"""
PROLIFIC = "?PROLIFIC_PID=5f0c0ffee0ddba11&STUDY_ID=st42&SESSION_ID=se7"


@contextmanager
def _server(tmp_path: Path, *, keyboard: bool = False, text: str = STUDY) -> Iterator[str]:
    study = tmp_path / "study.yaml"
    study.write_text(text % {"keyboard": "true" if keyboard else "false"})
    port = _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "xcook", "serve", SALAD, "--port", str(port), "--db",
                             str(tmp_path / "study.sqlite"), "--admin-token", "T", "--speed", "3",
                             "--study", str(study)], stderr=(tmp_path / "serve.log").open("w"))
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(400):
            assert proc.poll() is None, (tmp_path / "serve.log").read_text()
            try:
                httpx.get(f"{base}/api/study", timeout=1.0)
                break
            except httpx.TransportError:
                time.sleep(0.05)
        yield base
    finally:
        proc.terminate()
        proc.wait(10)


@contextmanager
def _browser(tmp_path: Path, **context: Any) -> Iterator[tuple[Any, list[str]]]:
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is a dev dependency (make setup)")
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian's Chromium is missing: `make test` installs it (apt-get install chromium)")
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS, env={"HOME": str(tmp_path)})
        page = browser.new_context(**context).new_page()
        problems: list[str] = []  # the page's own errors and failed loads (was: a 404 for /favicon.ico)
        page.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.on("dialog", lambda d: problems.append(f"a native dialog: {d.message}"))  # no alert()
        yield page, problems
        browser.close()


def _shot(page: Any, name: str, full_page: bool = True) -> None:
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / f"{name}.png"), full_page=full_page)


def _drive(page: Any, plan: list[str], until: str, press: Any, limit: float = 60.0) -> None:
    """Play like the scripted participant (``press(move, interact)``) until the selector is visible,
    within ``limit`` seconds of game time (the game's clock, which a busy machine slows, not fails)."""
    bot = Bot(page.evaluate("map"), plan)
    while not page.is_visible(until):
        state, seq = page.evaluate("[lastState, seq]")
        assert state is None or state["t"] <= limit, f"{until} did not appear within {limit:g} s of play"
        if state is not None:
            bot.seq = seq
            cmd = bot.decide(state)
            if cmd is not None:
                press(cmd["move"], cmd["interact"])
        page.wait_for_timeout(20)


def _keyboard(page: Any) -> Any:
    def press(move: str | None, interact: bool) -> None:
        if move:
            page.keyboard.press(KEYS[move])
        if interact:
            page.keyboard.press(" ")
    return press


def _pad(page: Any) -> Any:
    def press(move: str | None, interact: bool) -> None:
        if move:
            page.tap(f"#pad button[data-move={move}]")
        if interact:
            page.tap("#pad button[data-act]")
    return press


def _answer_survey(page: Any) -> None:
    page.wait_for_selector("#survey", state="visible", timeout=60_000)
    for name, value in (("helpful", 6), ("attention", 2), ("efficient", 5)):
        page.check(f"input[name={name}][value='{value}']")
    page.check("input[name=manipulation][value='yes']")


def test_a_prolific_participant_walks_the_study_in_chromium(tmp_path: Path) -> None:
    with _server(tmp_path) as base, _browser(tmp_path, viewport={"width": 1280, "height": 800}) as (page, problems):
        redirected: list[str] = []
        page.route("https://app.prolific.com/**", lambda route: (redirected.append(route.request.url),
                                                                 route.fulfill(body="back on Prolific")))
        page.goto(base + "/" + PROLIFIC)
        page.wait_for_selector("#consent", state="visible")
        consent = page.inner_text("#consent")
        assert "Ethics reference EX-1" in consent and "a@uni.example" in consent  # the study file's consent
        _shot(page, "desktop-1-consent")
        page.click("#consent-go")
        assert "tick the box" in page.inner_text("#error")  # no consent, no study
        page.check("#agree")
        page.click("#consent-go")
        page.wait_for_selector("#instructions", state="visible")
        _shot(page, "desktop-2-instructions")
        page.click("#train-go")
        page.wait_for_selector("#quiz", state="visible")
        page.check("input[name=q-act][value='Click it']")
        _shot(page, "desktop-3-quiz")
        page.click("#quiz-form button[type=submit]")  # wrong: back to the instructions, told so
        page.wait_for_selector("#instructions", state="visible")
        assert "not right" in page.inner_text("#note")
        page.click("#train-go")
        page.check("input[name=q-act][value='Face it and press space']")
        page.click("#quiz-form button[type=submit]")  # right: the training starts
        page.wait_for_selector("#game", state="visible")
        page.wait_for_function("lastState !== null")
        assert page.is_hidden("#explanation")  # alone: no robot, no explanations
        assert "lettuce" in page.inner_text("#legend") and "the robot" not in page.inner_text("#legend")
        _shot(page, "desktop-4-training")
        _drive(page, ["plate-rack", "serve"], "#intro", _keyboard(page))  # fetch the plate alone
        assert "Training done" in page.inner_text("#intro-note")  # said on the page, not in an alert()
        example = page.inner_text("#example")  # a real disparity explanation of this kitchen
        assert "expected" in example and "I am waiting" not in example
        _shot(page, "desktop-5-intro")
        page.click("#main-go")
        page.wait_for_selector("#game", state="visible")
        # the participant waits: the heuristic robot explains after 9.3 s of idleness
        page.wait_for_selector("#explanation .text", timeout=60_000)
        panel = page.inner_text("#explanation")
        assert "The robot will do" in panel and "You should do" in panel and "Before your next step" in panel
        assert re.search(r"the robot, \d+ s into the task new", panel)  # who said it, when; the newest marked
        assert not re.search(r"\([a-z-]+ [a-z0-9 -]+\)", panel)  # no raw fluent notation
        assert "the robot" in page.inner_text("#legend")
        _shot(page, "desktop-6-task")
        assert page.inner_text("#orders").startswith("Orders: Make the salad")  # the order by its phrase
        _answer_survey(page)
        assert "Please choose 2 here." in page.inner_text("#survey")  # the attention item among the others
        _shot(page, "desktop-7-survey")
        page.click("#survey-form button[type=submit]")
        page.wait_for_selector("#done", state="visible")
        assert "DONE1234" in page.inner_text("#done")  # the completion code
        _shot(page, "desktop-8-done")
        page.wait_for_url(re.compile(r"app\.prolific\.com"), timeout=15_000)  # then the redirect
        assert redirected == ["https://app.prolific.com/submissions/complete?cc=DONE1234"]
        assert problems == []
        auth = {"Authorization": "Bearer T"}
        z = zipfile.ZipFile(io.BytesIO(httpx.get(f"{base}/api/admin/export", headers=auth).content))
    (log,) = [n for n in z.namelist() if n.startswith("logs/")]
    header = json.loads(z.read(log).decode().split("\n", 1)[0])
    assert header["source"]["details"]["platform_id"] == "5f0c0ffee0ddba11"
    assert header["source"]["details"]["study_id"] == "st42"
    for name in ("surveys.csv", "training.csv", "quiz.csv", "participants.csv"):
        rows = list(csv.DictReader(io.StringIO(z.read(name).decode())))
        assert rows and {r["platform_id"] for r in rows} == {"5f0c0ffee0ddba11"}, name
    (survey,) = csv.DictReader(io.StringIO(z.read("surveys.csv").decode()))
    assert survey["attention_ok"] == "true" and survey["manipulation_ok"] == "true" and survey["helpful"] == "6"
    quiz = list(csv.DictReader(io.StringIO(z.read("quiz.csv").decode())))
    assert [q["passed"] for q in quiz] == ["false", "true"]
    (person,) = csv.DictReader(io.StringIO(z.read("participants.csv").decode()))
    assert person["phase"] == "done" and person["viewport"] == "1280x800" and person["quiz_attempts"] == "2"
    assert person["latency_ms_median"] != ""  # the page measured its round trips


def test_a_phone_participant_plays_with_the_touch_pad(tmp_path: Path) -> None:
    phone = {"viewport": {"width": 390, "height": 844}, "has_touch": True, "is_mobile": True,
             "device_scale_factor": 2}
    with _server(tmp_path) as base, _browser(tmp_path, **phone) as (page, problems):
        page.goto(base + "/" + PROLIFIC.replace("5f0c0ffee0ddba11", "phone1"))
        page.wait_for_selector("#consent", state="visible")
        _shot(page, "phone-1-consent")
        page.tap("#agree")
        page.tap("#consent-go")
        page.wait_for_selector("#instructions", state="visible")
        assert "pad" in page.inner_text("#instructions") and "arrow keys" not in page.inner_text("#instructions")
        _shot(page, "phone-2-instructions")
        page.tap("#train-go")
        page.tap("input[name=q-act][value='Face it and press space']")
        _shot(page, "phone-3-quiz")
        page.tap("#quiz-form button[type=submit]")
        page.wait_for_selector("#game", state="visible")
        page.wait_for_function("lastState !== null")
        assert page.is_visible("#pad")
        _shot(page, "phone-4-training")
        _drive(page, ["plate-rack", "serve"], "#intro", _pad(page))  # the whole training by touch
        _shot(page, "phone-5-intro")
        page.tap("#main-go")
        page.wait_for_selector("#explanation .text", timeout=60_000)
        canvas, panel = page.locator("#kitchen").bounding_box(), page.locator("#explanation").bounding_box()
        assert canvas["x"] >= 0 and canvas["x"] + canvas["width"] <= 390  # the kitchen fits the screen's width
        assert panel["y"] >= canvas["y"] + canvas["height"]  # the explanation panel below the kitchen
        assert page.evaluate("document.documentElement.scrollWidth") <= 390  # nothing overflows sideways
        pad, text = page.locator("#pad").bounding_box(), page.locator("#explanation .text").first.bounding_box()
        assert pad["y"] >= 0 and pad["y"] + pad["height"] <= 844  # the pad on the screen, wherever the page is
        assert text["y"] + text["height"] <= pad["y"]  # the explanation's first sentence readable above the pad
        _shot(page, "phone-6-task")
        _shot(page, "phone-6-task-screen", full_page=False)  # what the participant sees at once
        _answer_survey(page)
        _shot(page, "phone-7-survey")
        page.tap("#survey-form button[type=submit]")
        page.wait_for_selector("#done", state="visible")
        _shot(page, "phone-8-done")
        assert problems == []
        progress = httpx.get(f"{base}/api/admin/participants", headers={"Authorization": "Bearer T"})
    (person,) = progress.json()["participants"]
    assert person["viewport"] == "390x844" and person["phase"] == "done"


def test_a_study_that_needs_a_keyboard_tells_a_phone_before_the_consent(tmp_path: Path) -> None:
    phone = {"viewport": {"width": 390, "height": 844}, "has_touch": True, "is_mobile": True}
    with _server(tmp_path, keyboard=True) as base, _browser(tmp_path, **phone) as (page, problems):
        page.goto(base + "/")
        page.wait_for_selector("#keyboard", state="visible")
        assert "needs a computer with a keyboard" in page.inner_text("#keyboard") and page.is_hidden("#consent")
        _shot(page, "phone-0-keyboard-required")
        assert problems == []


MTURK_STUDY = """
title: Cooking with a robot (MTurk test)
conditions: {control: 1}
tries: 0
time_limit: 3
keyboard_required: %(keyboard)s
survey:
  - {id: efficient, text: We worked together efficiently.}
platform: {name: mturk, completion_code: MT-DONE-77}
"""


def test_an_mturk_worker_ends_by_submitting_the_assignment_to_mturk(tmp_path: Path) -> None:
    with _server(tmp_path, text=MTURK_STUDY) as base, \
            _browser(tmp_path, viewport={"width": 1280, "height": 800}) as (page, problems):
        posted: list[tuple[str, str, str]] = []
        page.route("https://workersandbox.mturk.com/**", lambda route: (
            posted.append((route.request.method, route.request.url, route.request.post_data or "")),
            route.fulfill(body="back on MTurk")))
        page.goto(base + "/?workerId=W9&hitId=H3&assignmentId=A7&turkSubmitTo=https%3A%2F%2Fworkersandbox.mturk.com")
        page.wait_for_selector("#consent", state="visible")
        page.check("#agree")
        page.click("#consent-go")
        page.wait_for_selector("#intro", state="visible")  # no training, no quiz: the task's introduction
        page.click("#main-go")
        page.wait_for_selector("#survey", state="visible", timeout=60_000)  # 3 s of play
        page.check("input[name=efficient][value='5']")
        page.click("#survey-form button[type=submit]")
        page.wait_for_selector("#mturk-submit", state="visible")
        assert "MT-DONE-77" in page.inner_text("#done") and "Submit the HIT" in page.inner_text("#done")
        _shot(page, "desktop-9-mturk-done")
        page.wait_for_url(re.compile(r"^https://workersandbox\.mturk\.com/"), timeout=15_000)  # posted after 4 s
        assert posted == [("POST", "https://workersandbox.mturk.com/mturk/externalSubmit",
                           "assignmentId=A7&code=MT-DONE-77")]
        assert problems == []
