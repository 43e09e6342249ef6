"""What every run result says of its folder and its ending (light: no run machinery)."""

from __future__ import annotations

from pathlib import Path

from fleet.run.ends import is_ok


class RunFiles:
    """What a run's result says of its folder (``run_dir``) and ending (``ended``)."""

    run_dir: Path
    ended: str

    @property
    def ok(self) -> bool:
        """The run went to its end, the planner's or a cap (not failed, not interrupted)."""
        return is_ok(self.ended)

    @property
    def summary_path(self) -> Path:
        return self.run_dir / "summary.json"

    @property
    def config_path(self) -> Path:
        """The run's ``config.toml``: running it again repeats the run."""
        return self.run_dir / "config.toml"
