"""The trace format (JSON Lines, gzip when the name ends in `.gz`), written by every backend.

`model` holds the typed model (header, events, end record, the field table of a sample),
`read.read_trace` is the one reader (report, verifier and sweeps all use it), and `write` the
atomic writer with the fast sample encoder.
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
