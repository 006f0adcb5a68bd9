"""What the browser and the server say to each other (pydantic models; every message is validated).

Browser -> server over the websocket (JSON in text frames - a binary frame is refused -, at most
:data:`MAX_MESSAGE` bytes of UTF-8, at most
:data:`MAX_RATE` messages per second): ``{"type": "input", "seq": N, "move": "up"|..|null,
"interact": bool, "action": id|null}`` - one key press (``seq`` increases; the server acknowledges
the highest one it applied, after the tick it was applied on is on disk; ``action``: one of the
``options`` the last ``state`` listed, started instead of space's first) - and ``{"type": "ping",
"rtt": ms}`` (``rtt``: the last round trip the page measured).

Server -> browser: ``start`` (the kitchen: layout, stations, agents, orders), ``state`` (one tick,
already committed: time, agents, fluents, held objects, ``ack``, the participant's ``options``:
the actions it could start where it stands, ``{id, label}``, space's first; ``waiting``: the running
actions it waits for), ``explanation`` (what the robot
told the participant), ``end`` (the outcome), ``error`` (a rejected message and why; the game goes on).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from xcook.runtime.player import Move

MAX_MESSAGE = 1024  # bytes (of UTF-8)
MAX_RATE = 40  # messages per second (a held key repeats at ~30 Hz)
MAX_BODY = 64 * 1024  # bytes of an HTTP request body (a survey with 2,000 characters of comments: < 13 kB)


class _Msg(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)  # no coercion: "seq": true is refused


class Input(_Msg):
    type: Literal["input"]
    seq: int = Field(ge=1, le=2**53)
    move: Move | None = None
    interact: bool = False
    action: str | None = Field(default=None, min_length=1, max_length=200)


class Ping(_Msg):
    type: Literal["ping"]
    rtt: float | None = Field(default=None, ge=0, le=60_000)  # the last ping's round trip, ms (the page measures it)


ClientMessage = Annotated[Input | Ping, Field(discriminator="type")]
_CLIENT: TypeAdapter[Input | Ping] = TypeAdapter(ClientMessage)


def parse_client(text: str) -> Input | Ping | str:
    """The message (the text of a websocket text frame), or why it is rejected (one line)."""
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_MESSAGE:
        return f"message too large ({size} bytes, at most {MAX_MESSAGE})"
    try:
        return _CLIENT.validate_json(text)
    except ValidationError as err:
        first = err.errors()[0]
        where = ".".join(str(p) for p in first["loc"]) or "message"
        return f"invalid message: {where}: {first['msg']}"


PlatformId = Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]{1,100}$")]


class Recruitment(_Msg):
    """The recruitment platform's URL parameters the page arrived with (Prolific, MTurk)."""

    PROLIFIC_PID: PlatformId | None = None
    STUDY_ID: PlatformId | None = None
    SESSION_ID: PlatformId | None = None
    workerId: PlatformId | None = None
    assignmentId: PlatformId | None = None
    hitId: PlatformId | None = None


class Consent(_Msg):
    consent: bool
    recruitment: Recruitment = Recruitment()
    viewport: str = Field(default="", pattern=r"^(\d{1,5}x\d{1,5})?$")  # the page's width x height, CSS pixels


class QuizAnswers(_Msg):
    answers: dict[Annotated[str, Field(max_length=40)], Annotated[str, Field(max_length=200)]] = Field(max_length=20)


class NewGame(_Msg):
    kind: Literal["training", "main"]
