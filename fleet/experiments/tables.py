"""Markdown of the reports: one table row per claim, the verdict derived from the numbers.

:func:`claims_table` is shared by an experiment's own ``report.md`` and by
``docs/RESULTS.md`` (:mod:`fleet.experiments.results_md`), so both say the same thing.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from fleet.experiments.claims import Claim, Verdict

HEADER = ("result", "paper", "ours", "runs", "criterion", "verdict", "why (measured)")


def cell(text: Any) -> str:
    """``text`` made safe for one markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ").strip() or "—"


def claim_row(claim: Claim) -> list[str]:
    v = claim.verdict
    why = claim.why if v is not Verdict.MATCH else ""
    return [claim.result, claim.paper, claim.ours_text or "—", str(claim.runs),
            claim.rule.describe(claim.reference), f"**{v.value}**", why]


def claims_table(claims: Iterable[Claim]) -> str:
    """A markdown table of ``claims`` (:data:`HEADER` columns)."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    for c in claims:
        lines.append("| " + " | ".join(cell(x) for x in claim_row(c)) + " |")
    return "\n".join(lines) + "\n"


def report_claims(report: dict[str, Any]) -> list[Claim]:
    return [Claim.from_dict(d) for d in report.get("claims", [])]


def report_markdown(report: dict[str, Any]) -> str:
    """The ``report.md`` of one experiment: title, what it ran, the claims, the figures."""
    head = f"# {report['experiment']}: {report['title']}\n\n"
    n = report.get("run_count", 0)
    what = f"{n} fleet runs" if n else "no fleet runs (computed in this process)"
    meta = (f"{what}; --runs {report.get('runs')}, seed {report.get('seed')}; "
            f"{report.get('wall_time_s', 0):.0f} s on {report.get('jobs', 1)} worker(s) "
            f"({report.get('backend', 'local')}); made from {report.get('made_from', '?')}.\n\n")
    if report.get("error"):
        meta += f"**The experiment failed**: {report['error']}\n\n"
    figs = "".join(f"![{f}]({f})\n" for f in report.get("figures", []))
    return head + meta + claims_table(report_claims(report)) + extra_tables(report) + ("\n" + figs if figs else "")


def extra_tables(report: dict[str, Any]) -> str:
    """The report's own tables (``tables``: title and markdown), each under a heading."""
    return "".join(f"\n**{t['title']}**\n\n{t['markdown']}" for t in report.get("tables", []))
