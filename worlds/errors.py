"""The one exception the world loader raises, carrying every problem it found."""

from __future__ import annotations

from collections.abc import Sequence


class WorldError(ValueError):
    """A world file (or world reference) that cannot be used.

    Attributes
    ----------
    problems : list of str
        Every problem found, each ``"file:line: key: problem"``, in file order.

    ``str(err)`` is the first problem, followed by ``"(and N more)"`` when there are others,
    so that a command line can report it in one line.
    """

    def __init__(self, problems: Sequence[str]) -> None:
        if not problems:
            raise ValueError("WorldError needs at least one problem")
        self.problems = list(problems)
        first = self.problems[0]
        more = len(self.problems) - 1
        super().__init__(first if more == 0 else f"{first} (and {more} more)")
