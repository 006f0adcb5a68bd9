"""Recruitment platforms: the participant ids Prolific (``PROLIFIC_PID``, ``STUDY_ID``,
``SESSION_ID``) and MTurk (``workerId``, ``hitId``, ``assignmentId``) put in the study's URL, which
the page forwards with the consent; and what the last page gives back to the platform (a completion
code, or a redirect to the platform with it)."""

from __future__ import annotations

from xcook.logs import schema as logs
from xcook.server.db import ParticipantRow, Recruit
from xcook.server.protocol import Recruitment
from xcook.server.studyfile import Platform

MTURK_PREVIEW = "ASSIGNMENT_ID_NOT_AVAILABLE"  # what MTurk sends while a worker only previews the HIT


def recruit(params: Recruitment) -> Recruit:
    """Who sent the participant (Prolific's ids first); no platform id: nobody."""
    if params.PROLIFIC_PID:
        return Recruit("prolific", params.PROLIFIC_PID, params.STUDY_ID or "", params.SESSION_ID or "")
    if params.workerId:
        assignment = "" if params.assignmentId == MTURK_PREVIEW else params.assignmentId or ""
        return Recruit("mturk", params.workerId, params.hitId or "", assignment)
    return Recruit()


def with_recruit(header: logs.Header, r: Recruit) -> logs.Header:
    """The log header with the participant's platform ids (in ``source.details``)."""
    if not r.platform:
        return header
    details = {**header.source.details, "platform": r.platform, "platform_id": r.platform_id,
               "study_id": r.study_id, "platform_session": r.session_id}
    return header.model_copy(update={"source": header.source.model_copy(update={"details": details})})


def ending(platform: Platform, p: ParticipantRow) -> dict[str, str | None]:
    """What the last page shows for the participant's phase: the code and where to go with it."""
    code = {"done": platform.completion_code, "excluded": platform.excluded_code}.get(p.phase)
    return {"code": code, "redirect": platform.url(code)}
