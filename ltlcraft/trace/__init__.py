"""The trace format (JSON Lines, gzip when the name ends in `.gz`; or columnar `.npz`), written by
every backend.

`model` holds the typed model (header, events, end record, the field table of a sample),
`read.read_trace` is the one reader of either format (report, verifier and sweeps all use it),
`write` the atomic writer with the fast sample encoder, `columnar` the `.npz` layout and the
in-memory columns, `convert` the conversion between the formats.
"""
from __future__ import annotations

from ltlcraft.trace.model import (
    AGENT_FIELDS,
    AGENT_LAYOUT,
    EVENT_TYPES,
    FORMAT,
    RUN_FIELDS,
    RUN_LAYOUT,
    VERSION,
    Arrive,
    Claim,
    ContactLost,
    Event,
    Lead,
    Provide,
    Race,
    SpinEnd,
    SpinStart,
    SyncDetected,
    TraceEnd,
    TraceHeader,
    Yield,
    event_from_json,
    event_record,
)
from ltlcraft.trace.read import (
    MODES,
    Columns,
    Trace,
    iter_records,
    read_trace,
)
from ltlcraft.trace.write import SampleEncoder, TraceWriter, sample_record

__all__ = [
    "AGENT_FIELDS", "AGENT_LAYOUT", "EVENT_TYPES", "FORMAT", "MODES", "RUN_FIELDS", "RUN_LAYOUT", "VERSION",
    "Arrive", "Claim", "Columns", "ContactLost", "Event", "Lead", "Provide", "Race", "SampleEncoder",
    "SpinEnd", "SpinStart", "SyncDetected", "Trace", "TraceEnd", "TraceHeader", "TraceWriter", "Yield",
    "event_from_json", "event_record", "iter_records", "read_trace", "sample_record",
]
