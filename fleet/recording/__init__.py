"""Run recordings: the rerun recorder, its layout, readback and replay from telemetry.

- :class:`Recorder` / :class:`NullRecorder` (:mod:`.recorder`): what a run logs, on the
  ``sim_time`` and ``step`` timelines, to ``logs/<run-id>/recording.rrd`` and optionally a
  live viewer. Entity paths are documented in :mod:`.entities`; the default layout is in
  :mod:`.blueprint`.
- :func:`summarize` and :class:`Recording` (:mod:`.readback`): a file read back with
  ``rerun.chunk.RrdReader`` (entity paths, row counts, timeline ranges, vantage steps, a
  content hash that equal runs share; last poses; the logged maps).
- :func:`fleet.recording.replay.replay_tlog`: rebuild a run from its ``telemetry.tlog``
  (``fleet replay``); imported on demand, as it needs the MAVLink stack.
- ``fleet view RUN_DIR|FILE`` opens a recording in the ``rerun`` viewer (:mod:`.viewer`).

The names above are loaded on first use (rerun takes about a second to import), so that
``fleet --help`` and the verbs that record nothing start at once.
"""

from __future__ import annotations

from fleet._lazy import lazy_names
_LAZY = {
    "NullRecorder": "fleet.recording.null",
    "Recorder": "fleet.recording.recorder",
    "RecorderError": "fleet.recording.recorder",
    "Recording": "fleet.recording.readback",
    "summarize": "fleet.recording.readback",
}

__all__ = ["NullRecorder", "Recorder", "RecorderError", "Recording", "summarize"]


__getattr__, __dir__ = lazy_names("fleet.recording", _LAZY, globals())
