"""Rows of the reproduction: one claim of the paper, our number, and the verdict rule.

A :class:`Claim` is what ``docs/RESULTS.md`` shows in one row. Its verdict is never typed
in: :func:`verdict` derives it from the claim's numbers and its :class:`Rule`, so a changed
number changes the verdict. The rule of every row is one of three tests, with two
tolerances fixed per kind of quantity before anything is measured (:data:`VERDICT_RULE`
words it for the top of ``docs/RESULTS.md``):

==========  =======================================  ==================================
test        match                                    close
==========  =======================================  ==================================
``about``   ``|ours - reference| <= match``          ``|ours - reference| <= close``
``at_most`` ``ours <= reference + match``            ``ours <= reference + close``
``at_least`` ``ours >= reference - match``           ``ours >= reference - close``
==========  =======================================  ==================================

anything else ``differs``, and so does a row without a number of ours (the experiment
could not measure it). The reference is the paper's number where the paper gives one;
where a figure is qualitative, the reference is the criterion the row names (say, a
fraction of horizons found), and the paper column says so.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from enum import Enum
from typing import Any


class Check(str, Enum):
    """How our number is compared with the reference."""

    ABOUT = "about"
    AT_MOST = "at_most"
    AT_LEAST = "at_least"


class Verdict(str, Enum):
    MATCH = "match"
    CLOSE = "close"
    DIFFERS = "differs"


#: The verdict rule as ``docs/RESULTS.md`` states it at its top.
VERDICT_RULE = (
    "Each row compares our number with a reference: the paper's number, or, where the paper "
    "shows a figure without one, the criterion the row names (the paper column then says "
    "\"qualitative\"). The row's test and its two tolerances are in its *criterion* column "
    "and were fixed per kind of quantity before anything was measured:\n\n"
    "- `≈ p ± a (close ± b)`: **match** when |ours − p| ≤ a, **close** when |ours − p| ≤ b;\n"
    "- `≤ p + a (close + b)`: **match** when ours ≤ p + a, **close** when ours ≤ p + b;\n"
    "- `≥ p − a (close − b)`: **match** when ours ≥ p − a, **close** when ours ≥ p − b;\n"
    "- anything else, or no number of ours, **differs**.\n\n"
    "Rows that are not a match say why, from what was measured."
)


@dataclass(frozen=True)
class Rule:
    """A test with its match and close tolerances (``0 <= match <= close``), in ``unit``."""

    test: Check
    match: float
    close: float
    unit: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "test", Check(self.test))
        if not (math.isfinite(self.match) and math.isfinite(self.close)
                and 0 <= self.match <= self.close):
            raise ValueError(f"Rule tolerances must satisfy 0 <= match <= close, got "
                             f"{self.match!r}, {self.close!r}")

    def verdict(self, ours: float | None, reference: float) -> Verdict:
        if ours is None or not math.isfinite(float(ours)):
            return Verdict.DIFFERS
        v, p = float(ours), float(reference)
        if self.test is Check.ABOUT:
            miss = abs(v - p)
        elif self.test is Check.AT_MOST:
            miss = v - p
        else:
            miss = p - v
        if miss <= self.match + 1e-12:
            return Verdict.MATCH
        if miss <= self.close + 1e-12:
            return Verdict.CLOSE
        return Verdict.DIFFERS

    def describe(self, reference: float) -> str:
        """The criterion in words, e.g. ``≤ 26 + 0 (close + 4) steps``."""
        p, a, b = fmt(reference), fmt(self.match), fmt(self.close)
        unit = f" {self.unit}" if self.unit else ""
        if self.test is Check.ABOUT:
            return f"≈ {p} ± {a} (close ± {b}){unit}"
        if self.test is Check.AT_MOST:
            return f"≤ {p} + {a} (close + {b}){unit}"
        return f"≥ {p} − {a} (close − {b}){unit}"


def fmt(x: float | None, digits: int = 4) -> str:
    """A number as the tables print it: integers bare, others to ``digits`` significant
    digits; ``—`` for None."""
    if x is None:
        return "—"
    v = float(x)
    if not math.isfinite(v):
        return "—"
    if v == int(v) and abs(v) < 1e9:
        return str(int(v))
    return f"{v:.{digits}g}"


@dataclass(frozen=True)
class Claim:
    """One row: a claim of the paper and what we measured.

    Attributes
    ----------
    key : str
        Stable id, ``<experiment>.<what>`` (``fig4a.steps``).
    result : str
        What is compared, in words.
    paper : str
        The paper's statement (its numbers appear only here and in ``reference``).
    reference : float
        The number our value is tested against (the paper's, or the row's criterion).
    rule : Rule
    ours : float or None
        Our measured number (None when it could not be measured).
    ours_text : str
        Our number in words, with what it needs to be read (e.g. ``11 steps, finished``).
    runs : int
        How many runs or cases the number comes from.
    why : str
        The measured reason, shown when the verdict is not ``match``.
    """

    key: str
    result: str
    paper: str
    reference: float
    rule: Rule
    ours: float | None
    ours_text: str
    runs: int
    why: str = ""

    @property
    def verdict(self) -> Verdict:
        return self.rule.verdict(self.ours, self.reference)

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["rule"] = {"test": self.rule.test.value, "match": self.rule.match,
                     "close": self.rule.close, "unit": self.rule.unit}
        d["verdict"] = self.verdict.value
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Claim:
        """Read back :meth:`as_dict` (its stored verdict is ignored: it is derived)."""
        try:
            rule = Rule(**d["rule"])
            ours = d.get("ours")
            return cls(key=str(d["key"]), result=str(d["result"]), paper=str(d["paper"]),
                       reference=float(d["reference"]), rule=rule,
                       ours=None if ours is None else float(ours),
                       ours_text=str(d.get("ours_text", "")), runs=int(d["runs"]),
                       why=str(d.get("why", "")))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"claim {d.get('key', '?') if isinstance(d, dict) else d!r}: "
                             f"malformed ({exc})") from None


# ---------------------------------------------------------------- rules by kind of quantity

def steps_rule(paper_steps: int) -> Rule:
    """Step counts: the paper's count exactly; close within 15 % (at least one step)."""
    return Rule(Check.ABOUT, 0, max(1, round(0.15 * paper_steps)), "steps")


def bound_rule(unit: str, close: float) -> Rule:
    """A bound the paper states (``at most``): no slack to match."""
    return Rule(Check.AT_MOST, 0, close, unit)


def ratio_rule() -> Rule:
    """Ratios of lengths: within 5 % of the paper's ratio (close 15 %), as fractions."""
    return Rule(Check.ABOUT, 0.05, 0.15, "")


def gain_rule(paper_gain_pct: float) -> Rule:
    """Exposure gains in percent: within a quarter of the paper's gain or 1 point, whichever
    is larger (close: half, or 2 points)."""
    g = abs(paper_gain_pct)
    return Rule(Check.ABOUT, max(1.0, 0.25 * g), max(2.0, 0.5 * g), "%")


def share_rule(close: float = 0.1) -> Rule:
    """Shares of runs or samples that must reach a criterion: all of them (within 1 %) to
    match."""
    return Rule(Check.AT_LEAST, 0.01, close, "")
