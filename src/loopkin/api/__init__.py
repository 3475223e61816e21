"""The service layer: typed requests and results, and the rules about them, shared by the CLI and the HTTP app.

Both front ends build a :class:`PlanRequest` or :class:`SolveRequest`, call :func:`plan` or :func:`solve` (or
:func:`replay_page`), and present the result: the CLI as text, JSON and CSV files, the HTTP app as JSON, CSV and
HTML bodies. Every rule about what may be asked lives here, not in a front end:

- the defaults are the paper's example (Table 1, §3): B, M, E, Δ = 0.02 m, v_max = 0.25 m/s, dt = 1 ms;
- solving needs at least :data:`SAMPLES_PER_SEGMENT` samples on every segment (the limit and finite-difference
  checks run on the samples: a loop shorter than dt would go unseen);
- ``branch`` and ``base`` apply to one arm only (the arms have different branches and bases); a front end's own
  one-arm outputs (a CSV file) go through :meth:`SolveRequest.require_one_arm`;
- a front end may cap the samples of one request (``max_samples``); beyond it :class:`TooManySamples`.

Failures are :class:`~loopkin.errors.LoopkinError`\\ s whose words name parameters (``B``, ``vmax``, ``dt``,
``arm``), never a CLI flag or an HTTP field; :func:`error_fields` gives their parts as plain data.

The package's rooms: :mod:`~loopkin.api.requests` (what may be asked), :mod:`~loopkin.api.solve` (plan, solve,
replay), :mod:`~loopkin.api.fitting` (fit), :mod:`~loopkin.api.comparison` (compare), :mod:`~loopkin.api.placement`
(place), :mod:`~loopkin.api.arms` (arm records and limits tables), :mod:`~loopkin.api.export` (CSV, URScript, rosbag
as bytes), :mod:`~loopkin.api.errors` (errors as data).
Every public name is also here: ``from loopkin import api; api.plan(api.PlanRequest())``.
"""

from __future__ import annotations

from loopkin.api.arms import LIMIT_UNITS, ArmLoader, arm_names, arm_record, default_loader, limits_table, registry_names
from loopkin.api.comparison import MAX_RADII, CompareResult, compare
from loopkin.api.errors import error_fields
from loopkin.api.export import ChecksFailed, ExportResult, export, export_media_types, export_to
from loopkin.api.fitting import FastestFit, fit
from loopkin.api.placement import place, place_evaluations
from loopkin.api.requests import ALL_ARMS, SAMPLES_PER_SEGMENT, LimitsDocument, PlanRequest, SolveRequest
from loopkin.api.solve import PlanResult, SolveResult, check_resolution, plan, replay_page, solve
from loopkin.api.speed import FASTEST_DT, SPEED_LAWS, SpeedRequest
from loopkin.fit_grid import FIT_MIN_SAMPLES
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX

__all__ = [
    "ALL_ARMS",
    "DEFAULT_DT",
    "FASTEST_DT",
    "FIT_MIN_SAMPLES",
    "LIMIT_UNITS",
    "MAX_RADII",
    "PAPER_B",
    "PAPER_DELTA",
    "PAPER_E",
    "PAPER_M",
    "PAPER_VMAX",
    "SAMPLES_PER_SEGMENT",
    "SPEED_LAWS",
    "ArmLoader",
    "ChecksFailed",
    "CompareResult",
    "ExportResult",
    "FastestFit",
    "LimitsDocument",
    "PlanRequest",
    "PlanResult",
    "SolveRequest",
    "SolveResult",
    "SpeedRequest",
    "arm_names",
    "arm_record",
    "check_resolution",
    "compare",
    "default_loader",
    "error_fields",
    "export",
    "export_media_types",
    "export_to",
    "fit",
    "limits_table",
    "place",
    "place_evaluations",
    "plan",
    "registry_names",
    "replay_page",
    "solve",
]
