"""Run recordings: the rerun recorder, its layout, readback and replay from telemetry.

Entity paths are documented in :mod:`fleet.recording.entities`.
"""

from __future__ import annotations

from fleet.recording.readback import Recording, summarize
from fleet.recording.recorder import NullRecorder, Recorder, RecorderError

__all__ = ["NullRecorder", "Recorder", "RecorderError", "Recording", "summarize"]
