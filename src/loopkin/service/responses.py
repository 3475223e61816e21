"""The HTTP response documents, for the OpenAPI description and the contract tests: the handlers write their JSON
directly with orjson (:mod:`loopkin.service.app`), and the tests check that it matches these models. Every field
says its unit. The request bodies are in :mod:`loopkin.service.models`.

This module holds what every room shares: the model config of a document (:data:`DOCUMENT`), the service's own
answer (``GET /health``) and the error document every route may answer with. Each room's documents have a module of
their own: :mod:`~loopkin.service.motion_responses` (plan, solve), :mod:`~loopkin.service.feasibility_responses`
(fit, compare, place) and :mod:`~loopkin.service.arm_responses` (the registry, the limits table).
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

#: The model config of every response document: a field the document does not describe is an error.
DOCUMENT = ConfigDict(extra="forbid")


class Health(BaseModel):
    model_config = DOCUMENT
    status: str = Field(description='"ok" (no unit)')
    version: str = Field(description="loopkin version (no unit)")
    arms_loaded: list[str] = Field(description="arms whose models this worker holds (no unit)")
    pid: int | None = Field(
        default=None, description="process id of the worker that answered (no unit; only with GET /health?verbose)"
    )
    urdf: dict[str, str] | None = Field(
        default=None,
        description="arm → the path of its URDF on the server, for "
        "the arms loaded (no unit; only with GET /health?verbose)",
    )


class ErrorFields(BaseModel):
    """What was wrong, in the same words as the CLI's one-line error; the numbers behind it where there are some."""

    model_config = ConfigDict(extra="allow")
    kind: str = Field(description="error class, e.g. InvalidInput, JointLimitExceeded (no unit)")
    parameter: str | None = Field(description="the request field at fault (no unit)")
    problem: str = Field(description="what is wrong (no unit)")
    expected: str | None = Field(description="what would be valid, or what to do (no unit)")
    message: str = Field(description="the whole one-line message (no unit)")
    quantity: str | None = Field(default=None, description="infeasible motion: the quantity over its limit")
    joint: str | None = Field(default=None, description="infeasible motion: the joint (no unit)")
    t: float | None = Field(default=None, description="infeasible motion: time of the first bad sample [s]")
    sample: int | None = Field(default=None, description="infeasible motion: index of the first bad sample")
    value: float | None = Field(default=None, description="infeasible motion: the value [unit of the quantity]")
    limit: float | None = Field(default=None, description="infeasible motion: the limit [unit of the quantity]")


class ErrorResponse(BaseModel):
    model_config = DOCUMENT
    error: ErrorFields
