"""Asynchronous exchange: every agent broadcasts at its own instants.

Agent ``j`` broadcasts ``(x_j, v_j)`` at its own instants with intervals in ``(0, τ̄]``,
independently of the other agents; agent ``i`` uses, for each neighbour ``j``, the value
``j`` broadcast last.  The modes of :mod:`sdconsensus.modes` no longer decouple, so this
subpackage works with the whole network.  The argument is in ``docs/asynchronous.md``.

Which module owns which concept:

* :mod:`~sdconsensus.asynchronous.simulator` — the protocol (its variants, what a
  neighbour uses of a broadcast), broadcast instants and events, the exact event-driven
  simulator :func:`simulate_async` and its record :class:`AsyncSimulation`.
* :mod:`~sdconsensus.asynchronous.schedules` — the per-agent sampling laws
  (:func:`async_intervals`) and the exact rate of a periodic schedule
  (:func:`periodic_schedule_rate`).
* :mod:`~sdconsensus.asynchronous.search` — the slowest admissible periodic schedule
  with intervals in ``[h_min, τ̄]``: parametric families (:func:`schedule_instants`),
  admissibility, the search (:func:`async_upper_bound`) and its sweep over
  ``(τ̄, h_min)`` (:func:`async_brackets`).
* :mod:`~sdconsensus.asynchronous.functional` — the input-delay model
  (:class:`AsyncModel`) and the Lyapunov–Krasovskii certificate (vertex matrices,
  separable blocks, :class:`AsyncLKF`, :func:`certify_async`,
  :func:`check_async_certificate`).
* :mod:`~sdconsensus.asynchronous.forward` — the sharper certificate whose delay terms
  are weighted by the time to each agent's next broadcast, for intervals in
  ``[h_min, τ̄]`` (:class:`ForwardLKF`, :func:`certify_forward`,
  :func:`check_forward_certificate`).
* :mod:`~sdconsensus.asynchronous.experiment` — the empirical decay of a run, the Monte
  Carlo, the pipeline's experiment record and the table's :func:`summary_row`.

Coordinates: ``y = (x_1, v_1, …, x_n, v_n)`` (agent-major), ``y_j = (x_j, v_j)``.
"""

from __future__ import annotations

from sdconsensus.asynchronous.experiment import (
    async_decay,
    async_experiment,
    async_monte_carlo,
    bracket_rows,
    disagreement_norm,
    solve_line,
    summary_row,
)
from sdconsensus.asynchronous.forward import (
    ForwardCertificate,
    ForwardLKF,
    certify_forward,
    check_forward_certificate,
    forward_matrices,
    forward_vertices,
)
from sdconsensus.asynchronous.functional import (
    RELAXATIONS,
    VERTEX_CHECK_LIMIT,
    AsyncCertificate,
    AsyncLKF,
    AsyncModel,
    async_model,
    certify_async,
    check_async_certificate,
    separable_blocks,
    vertex_matrices,
)
from sdconsensus.asynchronous.schedules import (
    ASYNC_LAWS,
    async_intervals,
    cyclic_gaps,
    periodic_schedule_rate,
)
from sdconsensus.asynchronous.search import (
    FAMILIES,
    admissible,
    async_brackets,
    async_upper_bound,
    describe,
    schedule_instants,
)
from sdconsensus.asynchronous.simulator import (
    VARIANTS,
    AsyncSimulation,
    broadcast_events,
    broadcast_instants,
    broadcast_vector,
    check_async_variant,
    simulate_async,
)

__all__ = [
    "ASYNC_LAWS", "FAMILIES", "RELAXATIONS", "VARIANTS", "VERTEX_CHECK_LIMIT",
    "AsyncCertificate", "AsyncLKF", "AsyncModel", "AsyncSimulation", "ForwardCertificate",
    "ForwardLKF", "certify_forward", "check_forward_certificate", "forward_matrices",
    "forward_vertices",
    "admissible", "async_brackets", "async_decay", "async_experiment", "async_intervals",
    "async_model", "async_monte_carlo", "async_upper_bound", "bracket_rows",
    "broadcast_events", "broadcast_instants", "broadcast_vector", "certify_async",
    "check_async_certificate", "check_async_variant", "cyclic_gaps", "describe",
    "disagreement_norm", "periodic_schedule_rate", "schedule_instants", "separable_blocks",
    "simulate_async", "solve_line", "summary_row", "vertex_matrices",
]
