"""The study server: a FastAPI app over one spec and one study database.

HTTP (JSON; a participant sends ``Authorization: Bearer TOKEN``, the admin ``Bearer ADMIN_TOKEN``):

- ``GET /`` the page; ``GET /dashboard`` the researcher's page; ``GET /api/kitchen`` the spec's map;
  ``GET /api/study`` what the page shows before the consent (the study file's title, consent, quiz);
- ``POST /api/consent {"consent": true, "recruitment": {...}, "viewport": "WxH"}`` -> a new
  participant: ``{"token", "phase"}`` (the same recruitment platform id again: its own session, a new
  token); the condition is drawn at random among those furthest below their share of the
  participants who may still finish (balanced); ``false``: nothing stored, the no-consent code;
- ``GET /api/me`` the participant's phase (instructions, training, main, survey, done, excluded,
  dropped), training tries left, the quiz, the survey's items, the completion code;
  ``GET /api/example`` an example explanation (from a simulated run of the spec);
- ``POST /api/quiz {"answers": {...}}`` the comprehension quiz;
- ``POST /api/game {"kind": "training"|"main"}`` starts a game (training: at most ``tries`` tries;
  main: after a passed training, once); ``POST /api/survey {...}`` the post-survey;
- ``GET /api/admin/progress``, ``GET /api/admin/participants`` (the dashboard's rows),
  ``GET /api/admin/export`` (a zip of what ``xcook export`` writes).

A participant with no request and no connected game for the study file's inactivity timeout is
closed (:meth:`Study.close_inactive`, run a few times per timeout).

Request bodies are strict JSON (:class:`StrictJSONRoute`: NaN, Infinity and a key given twice are
refused with 422), at most :data:`~xcook.server.protocol.MAX_BODY` bytes (413 beyond), and a 422
says what is wrong without echoing the input back.

Websocket ``/api/ws?token=TOKEN``: plays the participant's current game (see
:mod:`xcook.server.protocol`). The server ticks the game at the spec's tick rate while the
participant is connected; a disconnect pauses the game, a reconnect with the token resumes it.
Each tick is committed to the database before its ``state`` message (which acknowledges the inputs
applied) is sent.
"""

from __future__ import annotations

import asyncio
import contextlib
import io
import json
import secrets
import tempfile
import threading
import time
import zipfile
from collections.abc import Callable, Coroutine
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from fastapi import FastAPI, Header, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from fastapi.routing import APIRoute
from pydantic import ValidationError

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.inputs import load_json
from xcook.logs.match import aog_digest
from xcook.logs.schema import Message, Outcome, dumps
from xcook.runtime.explain import CONDITIONS
from xcook.runtime.params import DEFAULT, Params
from xcook.runtime.replanning import BUDGET, recorded_plans
from xcook.server import dashboard
from xcook.server.db import Committer, ParticipantRow, Store, TickRow
from xcook.server.export import export
from xcook.server.game import Game
from xcook.server.protocol import MAX_BODY, MAX_RATE, Consent, Input, NewGame, Ping, QuizAnswers, parse_client
from xcook.server.recruit import ending, recruit, with_recruit
from xcook.server.studyfile import DEFAULT_STUDY, StudyFile
from xcook.server.workers import Handle, Runner, Setup

ACTIVE = ("instructions", "training", "main", "survey")  # phases a participant may leave the study in


@dataclass
class Stats:
    """The tick loop's timing, over every game: seconds from a tick's deadline to its ``state`` sent."""

    ticks: int = 0
    late: int = 0  # ticks sent more than one tick period after their deadline (missed)
    latency: list[float] = field(default_factory=list)

    def add(self, seconds: float, period: float) -> None:
        self.ticks += 1
        self.late += seconds > period
        self.latency.append(seconds)
        if len(self.latency) > 200_000:
            del self.latency[:100_000]

    def summary(self) -> dict[str, float]:
        lat = np.array(self.latency or [0.0]) * 1e3
        return {"ticks": self.ticks, "missed": self.late,
                "latency_ms_p50": round(float(np.percentile(lat, 50)), 3),
                "latency_ms_p95": round(float(np.percentile(lat, 95)), 3),
                "latency_ms_p99": round(float(np.percentile(lat, 99)), 3)}


@dataclass
class Study:
    """Everything the app serves: the spec, the database, the running games."""

    aog: ir.AoG
    spec: str
    store: Store
    admin_token: str
    params: Params = DEFAULT
    conditions: tuple[str, ...] = CONDITIONS
    tries: int = 3  # training tries; 0: no training
    training_time: float = 60.0
    speed: float = 1.0  # game seconds per wall second (tests run faster than real time)
    workers: int = 0  # processes computing the games' ticks (0: threads of this process; see workers.py)
    replan_budget: float | None = BUDGET  # seconds a replan may take (None: exact; xcook.runtime.replanning)
    file: StudyFile = DEFAULT_STUDY  # the study file (consent, quiz, survey, checks, platform, timeout)
    games: dict[str, tuple[int, Handle]] = field(default_factory=dict)  # participant -> (session, game)
    connected: set[str] = field(default_factory=set)
    latency: dict[str, list[float]] = field(default_factory=dict)  # participant -> round trips (ms) not yet stored
    stats: Stats = field(default_factory=Stats)
    rng: secrets.SystemRandom = field(default_factory=secrets.SystemRandom)
    committer: Committer = field(init=False)
    runner: Runner = field(init=False)
    _example: dict[str, object] | None = None

    def __post_init__(self) -> None:
        self.committer = Committer(self.store)
        config = self.file.model_dump_json()
        stored = self.store.get_meta("study")
        if stored not in (None, config) and self.store.details():
            raise XcookError(f"{self.store.path}: its participants took part under another study file (its "
                             f"consent, survey, checks or codes differ): serve it with that file, or give another "
                             f"--db", Kind.BAD_VALUE)
        self.store.set_meta("study", config)
        self.runner = Runner(Setup(self.aog, self.spec, self.params, self.training_time, self.replan_budget),
                             self.workers)

    def open_game(self, kind: str, condition: str, seed: int, participant: str) -> Handle:
        """A new game (in this process or a worker process: :mod:`xcook.server.workers`)."""
        return self.runner.open(kind, condition, seed, participant)

    def assign(self) -> str:
        """A condition among those furthest below their share of the participants who finished or may
        still finish (a dropout's slot goes to the next participant)."""
        counts = self.store.condition_counts(self.conditions)
        share = {c: counts[c] / self.file.conditions.get(c, 1) for c in self.conditions}
        low = min(share.values())
        return self.rng.choice([c for c in self.conditions if share[c] == low])

    def close_inactive(self, now: float | None = None) -> list[str]:
        """Close the study of every participant not connected and with no request for the inactivity
        timeout (its game ends as abandoned, its phase becomes ``dropped``, the stage it left at is
        kept). Returns the participants closed."""
        timeout = self.file.inactivity_timeout
        closed = []
        for p in self.store.inactive((now or time.time()) - timeout, ACTIVE):
            if p.id in self.connected:
                continue
            sid = None
            if p.id in self.games:
                sid, game = self.games.pop(p.id)
                self.store.end_session(sid, dumps(Outcome(tick=game.ticks, t=game.t, success=False,
                                                          reason=f"abandoned: inactive for {timeout:g} s",
                                                          data={"outcome": "abandoned"})))
                game.close()
            self.store.event(p.id, sid, "timeout")
            self.store.end_participant(p.id, "dropped", f"inactive for more than {timeout:g} s", stage=p.phase)
            closed.append(p.id)
        return closed

    def store_latency(self, pid: str, session: int | None) -> None:
        """The round trips measured since the last call, as one ``rtt`` event (a JSON list of ms)."""
        samples = self.latency.pop(pid, [])
        if samples:
            self.store.event(pid, session, "rtt", json.dumps([round(x, 1) for x in samples[-500:]]))

    def recover(self) -> list[str]:
        """After a restart: rebuild every unfinished game by replaying its recorded inputs (the
        episode is deterministic given its seed), so its participant can reconnect and go on. A
        game whose replay differs from its record (but for a replan's wall-clock solve time) is
        closed as interrupted. Returns what was done.
        A database whose sessions were played on another spec (another AoG) is refused first."""
        self.check_spec()
        notes = []
        for s in self.store.sessions():
            if s.outcome is not None:
                continue
            game = self.open_game(s.kind, s.condition, s.seed, s.participant)
            recorded = dict(self.store.ticks(s.id))
            played = self.store.inputs(s.id)
            replayed = game.replay([[Input.model_validate({"type": "input", **i}) for i in inputs]
                                    for _, inputs in played], recorded_plans(recorded))
            same = all(_same_tick(r, recorded[tick]) for r, (tick, _) in zip(replayed, played, strict=True))
            if same:
                self.games[s.participant] = (s.id, game)
                notes.append(f"session {s.id} ({s.participant}, {s.kind}): resumed at t = {game.t:g} s")
            else:
                game.close()
                last = max(recorded, default=0)
                outcome = Outcome(tick=last, t=round(last * game.tick, 9), success=False,
                                  reason="interrupted: the server stopped", data={"outcome": "interrupted"})
                self.store.end_session(s.id, dumps(outcome))
                notes.append(f"session {s.id} ({s.participant}, {s.kind}): closed as interrupted (its replay differs)")
        return notes

    def check_spec(self) -> None:
        """The database's sessions were played on this spec (their headers' AoG hash), else an error."""
        digest = aog_digest(self.aog)
        for s in self.store.sessions():
            header = json.loads(s.header)
            if header.get("aog") not in (None, digest):
                raise XcookError(f"{self.store.path}: its sessions were played on another spec "
                                 f"({header.get('spec') or '?'}, AoG {str(header.get('aog'))[:19]}), not on "
                                 f"{self.spec or self.aog.name} ({digest[:19]}): serve that spec, or give "
                                 f"another --db", Kind.BAD_VALUE)

    @cached_property
    def kitchen(self) -> dict[str, object]:
        """The spec's map as the page draws it before a game (a training game's kitchen, built once: a
        Game runs the planner)."""
        return Game(self.aog, self.spec, "training", self.conditions[0], 0, self.params, "-").kitchen()

    def example(self) -> dict[str, object]:
        """A real disparity explanation of the spec: the first one a simulated erring participant gets
        (each belief error in turn, under the mind then the heuristic policy), one that names a cause and
        is not a wait; else the first explanation at all."""
        if self._example is None:
            from xcook.runtime.episode import Episode, EpisodeConfig
            from xcook.runtime.humans import ERRORS, HumanTraits
            from xcook.runtime.mind import default_planner

            first: dict[str, object] | None = None
            for error, condition in ((e, c) for e in ERRORS if e != "none" for c in ("mind", "heuristic")):
                cfg = EpisodeConfig(condition=condition, params=self.params, traits=HumanTraits(error=error))
                ep = Episode(self.aog, cfg, default_planner(seed=0), spec=self.spec)
                while not ep.done():
                    for m in ep.tick():
                        if m.receiver != ep.mind.humans[0]:  # the participant's agent
                            continue
                        first = first or _explanation(m, self.aog)
                        if m.data.get("cause") is not None and "I am waiting" not in m.text:
                            self._example = _explanation(m, self.aog)
                            return self._example
            self._example = first or {"text": "", "data": {}}
        return self._example


def _same_tick(replayed: str, recorded: str) -> bool:
    """The tick records are equal but for a new plan's wall-clock solve time (``seconds``)."""
    if replayed == recorded:
        return True
    a, b = json.loads(replayed), json.loads(recorded)
    for rec in (a, b):
        plan = rec.get("extra", {}).get("replan", {}).get("plan")
        if isinstance(plan, dict):
            plan.pop("seconds", None)
    return bool(a == b)


def _bearer(authorization: str | None) -> str:
    if not authorization or not authorization.startswith("Bearer "):
        raise HTTPException(401, "missing 'Authorization: Bearer TOKEN'")
    return authorization[len("Bearer "):].strip()


def _refused(msg: str, loc: list[object] | None = None) -> JSONResponse:
    return JSONResponse({"detail": [{"loc": loc or ["body"], "msg": msg[:300], "type": "value_error"}]}, 422)


class StrictJSONRoute(APIRoute):
    """A route whose JSON body is read strictly (xcook.inputs.load_json: no NaN or Infinity, no key
    given twice) before FastAPI validates it."""

    def get_route_handler(self) -> Callable[[Request], Coroutine[Any, Any, Response]]:
        handler = super().get_route_handler()

        async def strict(request: Request) -> Response:
            body = await request.body()
            if body:
                try:
                    request._json = load_json(body.decode("utf-8"), "body")
                except UnicodeDecodeError as err:
                    return _refused(f"not UTF-8 text: byte {err.start + 1} cannot be decoded")
                except XcookError as err:
                    return _refused(err.diagnostics[0].message)
            response: Response = await handler(request)
            return response

        return strict


def _validation_error(request: Request, exc: Exception) -> JSONResponse:
    """422 with where and what is wrong (at most 20 errors), never the input itself."""
    errors = exc.errors() if isinstance(exc, RequestValidationError) else []
    return JSONResponse({"detail": [{"loc": [str(x)[:100] for x in e.get("loc", ())], "msg": str(e.get("msg"))[:300],
                                     "type": str(e.get("type"))} for e in errors[:20]]}, 422)


def create_app(study: Study) -> FastAPI:
    starting = threading.Lock()  # the request handlers run in a thread pool

    @contextlib.asynccontextmanager
    async def lifespan(_: FastAPI) -> Any:
        async def sweep() -> None:  # the inactivity timeout, checked a few times per timeout
            while True:
                await asyncio.sleep(min(30.0, study.file.inactivity_timeout / 4))
                with starting:  # on the loop: no websocket handler runs meanwhile; no game starts
                    study.close_inactive()

        task = asyncio.create_task(sweep())
        yield
        task.cancel()

    app = FastAPI(title="xcook study", docs_url=None, redoc_url=None, max_body_size=MAX_BODY, lifespan=lifespan)
    app.router.route_class = StrictJSONRoute
    app.add_exception_handler(RequestValidationError, _validation_error)
    page = resources.files("xcook.server").joinpath("static")

    def me(authorization: str | None) -> ParticipantRow:
        row = study.store.participant_by_token(_bearer(authorization))
        if row is None:
            raise HTTPException(403, "unknown session token")
        study.store.seen(row.id)
        return row

    def admin(authorization: str | None) -> None:
        if not secrets.compare_digest(_bearer(authorization).encode(), study.admin_token.encode()):  # any text
            raise HTTPException(403, "not the admin token")

    @app.get("/", response_class=HTMLResponse)
    def index() -> str:
        return page.joinpath("index.html").read_text(encoding="utf-8")

    @app.get("/dashboard", response_class=HTMLResponse)
    def dashboard_page() -> str:
        return page.joinpath("dashboard.html").read_text(encoding="utf-8")

    @app.get("/static/{name}")
    def static(name: str) -> Response:
        kinds = {".js": "text/javascript", ".css": "text/css", ".svg": "image/svg+xml"}
        suffix = Path(name).suffix
        f = page.joinpath(name)
        if suffix not in kinds or "/" in name or not f.is_file():
            raise HTTPException(404, "no such file")
        return Response(f.read_text(encoding="utf-8"), media_type=kinds[suffix])

    @app.get("/api/kitchen")
    def kitchen() -> dict[str, object]:
        return study.kitchen

    @app.get("/api/study")
    def about() -> dict[str, object]:
        """What the page shows before the consent (and the quiz's questions, without their answers)."""
        f = study.file
        quiz = [{"id": q.id, "text": q.text, "options": q.options} for q in f.quiz.questions] if f.quiz else []
        icons = sorted(n.name[len("icon-"):-len(".svg")] for n in page.iterdir() if n.name.startswith("icon-"))
        return {"title": f.title, "consent": f.consent.model_dump(), "keyboard_required": f.keyboard_required,
                "platform": f.platform.name, "quiz": quiz, "tries": study.tries, "training_time": study.training_time,
                "agents": [{"name": a.name, "kind": a.kind} for a in study.aog.agents], "icons": icons}

    @app.post("/api/consent")
    def consent(body: Consent) -> dict[str, object]:
        platform = study.file.platform
        if not body.consent:  # nothing is stored; the platform's "no consent" code, where it has one
            code = platform.no_consent_code
            return {"phase": "declined", "code": code, "redirect": platform.url(code)}
        r = recruit(body.recruitment)
        token = secrets.token_urlsafe(32)
        with starting:  # the conditions stay balanced when participants consent at once
            back = study.store.by_platform_id(r.platform, r.platform_id) if r.platform else None
            if back is not None:  # the same platform id again: its own session, not a second enrolment
                study.store.new_token(back.id, token, body.viewport)
                return {"token": token, "participant": back.id, "phase": back.phase, "resumed": True}
            pid = secrets.token_hex(6)
            phase = "instructions" if study.tries or study.file.quiz else "main"  # no training, no quiz: the task
            study.store.add_participant(pid, token, study.assign(), phase, r, body.viewport)
        return {"token": token, "participant": pid, "phase": phase, "resumed": False}

    @app.get("/api/me")
    def whoami(authorization: str | None = Header(default=None)) -> dict[str, object]:
        p = me(authorization)
        f = study.file
        items = [i.model_dump(exclude={"conditions"}) for i in f.items(p.condition)]
        manipulation = f.manipulation if f.manipulation and p.condition in f.manipulation.expected else None
        return {"participant": p.id, "phase": p.phase, "tries_left": study.tries - p.training_tries,
                "training_passed": p.training_passed, "playing": p.id in study.games,
                "quiz_needed": f.quiz is not None and not p.quiz_passed,
                "quiz_attempts_left": f.quiz.attempts - p.quiz_attempts if f.quiz else 0,
                "survey": items, "attention": f.attention.text if f.attention else None,
                "manipulation": manipulation.model_dump(include={"text", "options"}) if manipulation else None,
                **ending(f.platform, p)}

    @app.post("/api/quiz")
    def quiz(body: QuizAnswers, authorization: str | None = Header(default=None)) -> dict[str, object]:
        p = me(authorization)
        q = study.file.quiz
        if q is None or p.quiz_passed or p.phase != "instructions":
            raise HTTPException(409, f"no quiz to answer (phase {p.phase})")
        unknown = set(body.answers) - {x.id for x in q.questions}
        if unknown:
            raise HTTPException(422, f"no question {sorted(unknown)[0][:40]!r} in the quiz")
        wrong = sum(body.answers.get(x.id) != x.answer for x in q.questions)
        attempts = study.store.add_quiz(p.id, body.answers, wrong == 0)
        if wrong == 0 and not study.tries:
            study.store.set_phase(p.id, "main")  # no training: the task opens
        elif wrong and attempts >= q.attempts:
            study.store.end_participant(p.id, "excluded", f"the quiz failed {attempts} times", stage="quiz")
        phase = study.store.participant(p.id).phase
        return {"passed": wrong == 0, "wrong": wrong, "attempts_left": max(0, q.attempts - attempts), "phase": phase}

    @app.get("/api/example")
    def example() -> dict[str, object]:
        return study.example()

    @app.post("/api/game")
    def new_game(body: NewGame, authorization: str | None = Header(default=None)) -> dict[str, object]:
        with starting:  # a double click must not start two games (the second one's checks see the first)
            return _new_game(body, me(authorization))

    def _new_game(body: NewGame, p: ParticipantRow) -> dict[str, object]:
        if p.id in study.games:
            raise HTTPException(409, "a game is already running: connect to the websocket to play it")
        if study.file.quiz is not None and not p.quiz_passed:
            raise HTTPException(409, "answer the quiz on the instructions first")
        if body.kind == "training":
            if p.phase not in ("instructions", "training") or p.training_passed:
                raise HTTPException(409, f"training is over (phase {p.phase})")
            if p.training_tries >= study.tries:
                raise HTTPException(409, "no training tries left")
            study.store.set_phase(p.id, "training", tries=p.training_tries + 1)
        elif p.phase != "main":
            raise HTTPException(409, f"the main task is not open (phase {p.phase})")
        seed = study.rng.randrange(2**31)
        game = study.open_game(body.kind, p.condition, seed, p.id)
        header = with_recruit(game.header(), study.store.recruit(p.id))
        sid = study.store.add_session(p.id, body.kind, p.condition, seed, dumps(header))
        study.games[p.id] = (sid, game)
        return {"session": sid, "kind": body.kind, "time_limit": game.kitchen()["time_limit"]}

    @app.post("/api/survey")
    def survey(body: dict[str, Any], authorization: str | None = Header(default=None)) -> dict[str, object]:
        p = me(authorization)
        if p.phase != "survey":
            raise HTTPException(409, f"the survey is not open (phase {p.phase})")
        try:  # the items asked under the participant's condition, and the checks
            answers = study.file.survey_model(p.condition).model_validate(body).model_dump()
        except ValidationError as err:
            raise RequestValidationError(err.errors()) from None
        study.store.add_survey(p.id, answers, study.file.checks(p.condition, answers))
        return {"phase": "done", **ending(study.file.platform, study.store.participant(p.id))}

    @app.get("/api/admin/participants")
    def participants(authorization: str | None = Header(default=None)) -> dict[str, object]:
        admin(authorization)
        rows = dashboard.rows(study.store)
        return {"participants": rows, "conditions": dashboard.totals(rows, study.conditions),
                "open_games": len(study.games), "playing": len(study.connected)}

    @app.get("/api/admin/progress")
    def progress(authorization: str | None = Header(default=None)) -> dict[str, object]:
        admin(authorization)
        commits = np.array(study.store.commit_seconds or [0.0]) * 1e3
        return {**study.store.progress(), "playing": len(study.connected), "open_games": len(study.games),
                "loop": study.stats.summary(),
                "commit_ms_p50": round(float(np.percentile(commits, 50)), 3),
                "commit_ms_p99": round(float(np.percentile(commits, 99)), 3),
                "ticks_per_commit": round(float(np.mean(study.committer.batches or [0])), 2)}

    @app.get("/api/admin/export")
    def export_zip(authorization: str | None = Header(default=None)) -> Response:
        admin(authorization)
        buf = io.BytesIO()
        with tempfile.TemporaryDirectory() as tmp:
            export(study.store, tmp)
            with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
                for f in sorted(Path(tmp).rglob("*")):
                    if f.is_file():
                        z.write(f, f.relative_to(tmp).as_posix())
        return Response(buf.getvalue(), media_type="application/zip",
                        headers={"Content-Disposition": "attachment; filename=study-export.zip"})

    @app.websocket("/api/ws")
    async def play(ws: WebSocket, token: str = "") -> None:
        await ws.accept()
        p = study.store.participant_by_token(token) if token else None
        if p is None:
            await ws.send_json({"type": "error", "reason": "unknown session token"})
            await ws.close(code=4403)
            return
        if p.id not in study.games:
            await ws.send_json({"type": "error", "reason": "no game is running: start one first"})
            await ws.close(code=4404)
            return
        if p.id in study.connected:
            await ws.send_json({"type": "error", "reason": "this session is already open in another window"})
            await ws.close(code=4409)
            return
        study.connected.add(p.id)
        sid = study.games[p.id][0]
        study.store.event(p.id, sid, "connect")
        try:
            await _play(study, ws, p.id)
        finally:
            study.connected.discard(p.id)
            study.store_latency(p.id, sid)
            study.store.event(p.id, sid, "disconnect")
            study.store.seen(p.id)

    return app


async def _play(study: Study, ws: WebSocket, pid: str) -> None:
    sid, game = study.games[pid]
    await ws.send_json({"type": "start", "session": sid, **game.kitchen(),
                        "resumed_at": game.t})
    reader = asyncio.create_task(_read(ws, game, study.speed, study.latency.setdefault(pid, [])))
    ticker = asyncio.create_task(_tick(study, ws, pid, sid, game))
    done, pending = await asyncio.wait({reader, ticker}, return_when=asyncio.FIRST_COMPLETED)
    for t in pending:
        t.cancel()
        with contextlib.suppress(asyncio.CancelledError, WebSocketDisconnect, RuntimeError):
            await t
    for t in done:
        err = t.exception()
        if err is not None and not isinstance(err, WebSocketDisconnect | RuntimeError):
            raise err
    if ticker in done and ticker.exception() is None:
        with contextlib.suppress(WebSocketDisconnect, RuntimeError):
            await ws.close()


async def _read(ws: WebSocket, game: Handle, speed: float, latency: list[float]) -> None:
    """Validate every message; inputs wait for the next tick. Bad ones get an ``error`` reply.
    The rate limit is per second of game time (``speed`` game seconds pass per wall second). A
    ping's measured round trip goes to ``latency``."""
    window: list[float] = []
    while True:
        frame = await ws.receive()
        if frame["type"] == "websocket.disconnect":
            raise WebSocketDisconnect(frame.get("code", 1000))
        text = frame.get("text")
        now = time.monotonic()
        window = [t for t in window if (now - t) * speed < 1.0]
        window.append(now)
        if len(window) > MAX_RATE:
            await ws.send_json({"type": "error", "reason": f"too many messages (at most {MAX_RATE} per second)"})
            continue
        msg = parse_client(text) if isinstance(text, str) else "binary frames are refused: send JSON text"
        if isinstance(msg, str):
            await ws.send_json({"type": "error", "reason": msg})
        elif isinstance(msg, Input):
            if msg.seq <= game.received:
                await ws.send_json({"type": "error", "reason": f"input seq {msg.seq} is not above the last "
                                    f"({game.received})"})
                continue
            game.received = msg.seq
            game.inputs.append(msg)
        elif isinstance(msg, Ping):
            if msg.rtt is not None:
                latency.append(msg.rtt)
            await ws.send_json({"type": "pong"})


async def _tick(study: Study, ws: WebSocket, pid: str, sid: int, game: Handle) -> None:
    loop = asyncio.get_running_loop()
    period = game.tick / study.speed
    deadline = loop.time()
    while not game.done():
        deadline += period
        delay = deadline - loop.time()
        if delay > 0:
            await asyncio.sleep(delay)
        elif delay < -5 * period:  # far behind (the machine stalled): start afresh, count the gap
            study.stats.late += int(-delay / period)
            deadline = loop.time()
        step = await game.step()  # computed off the event loop (a thread, or a worker process)
        row = TickRow(sid, step.tick, step.record, step.applied, tuple(dumps(m) for m in step.messages))
        await study.committer.commit(row)  # on disk before the state acknowledges the inputs
        game.ack = game.applied
        await ws.send_json({**step.state, "ack": game.ack})
        for m in step.messages:  # another human of the spec is simulated: what it is told is logged, not shown
            if m.receiver in (None, game.human):
                await ws.send_json(_explanation(m, game.aog))
        study.stats.add(loop.time() - deadline, period)
    outcome = game.outcome()
    study.store.end_session(sid, dumps(outcome))
    del study.games[pid]
    game.close()
    p = study.store.participant(pid)
    if game.kind == "training":
        if outcome.success:
            study.store.set_phase(pid, "main", passed=True)
        elif p.training_tries >= study.tries:
            study.store.end_participant(pid, "excluded", f"the training failed {p.training_tries} times", "training")
    else:
        study.store.set_phase(pid, "survey")
    phase = study.store.participant(pid).phase
    await ws.send_json({"type": "end", "kind": game.kind, "success": outcome.success, "reason": outcome.reason,
                        "order_times": outcome.order_times, "phase": phase})


def _explanation(m: Message, aog: ir.AoG) -> dict[str, object]:
    """The explanation panel's content, in words: the text, who says it and when, both agents' goals and
    next actions, what the human's expected action needs and changes (each fluent as a sentence)."""
    d = m.data
    words = d.get("words") if isinstance(d.get("words"), dict) else {}
    robots = [a.name for a in aog.agents if a.kind == "robot"]
    return {"type": "explanation", "t": m.t, "text": m.text, "level": m.level, "from": m.sender, "to": m.receiver,
            "speaker": m.sender if len(robots) > 1 else "the robot",
            "robot_goal": d.get("robot_goal"), "human_goal": d.get("human_goal"),
            "robot_action": d.get("robot_action_text"), "human_action": d.get("human_action_text"),
            "before": d.get("before"), "after_add": d.get("after_add"), "after_delete": d.get("after_delete"),
            "words": words, "levels": d.get("levels")}
