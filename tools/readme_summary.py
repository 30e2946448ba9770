"""Regenerate the README's ledger summary (between the markers) from ``figures/results.json``, and its table of input limits.

Run by ``make replicate``; ``tests/test_readme.py`` fails if a README block is stale.
"""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
START, END = "<!-- ledger-summary:start -->", "<!-- ledger-summary:end -->"
LIMITS_START, LIMITS_END = "<!-- input-limits:start -->", "<!-- input-limits:end -->"


def block(results: dict) -> str:
    rows = {r["id"]: r for r in results["ledger"]}
    reading = next(iter(results["readings"]))
    lines = [
        START,
        "",
        f"| quantity | published | as printed | rel. error | status | reading `{reading}` | rel. error | status |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for rid in ("gamma_opt.RC", "gamma_opt.SDH.folded", "gamma_opt.SDH.open", "gamma_opt.MJC", "level.RC", "level.SDH", "level.MJC", "audit.hinf.SDH.folded", "audit.level.MJC"):
        r = rows[rid]
        lines.append(
            f"| {r['quantity']} | {r['published']:.4g} | {r['reproduced']:.4g} | {r['rel_error']:.1%} | {r['status']} "
            f"| {r['reading_reproduced']:.4g} | {r['reading_rel_error']:.1%} | {r['reading_status']} |"
        )
    lines.append("")
    for label, summary in (("as printed", results["ledger_summary"]), (f"reading `{reading}`", results["readings"][reading]["ledger_summary"])):
        counts = "; ".join(f"{g}: {v['reproduced']} reproduced, {v['deviates']} deviate" for g, v in sorted(summary.items()))
        lines.append(f"Ledger rows by group, {label}: {counts}.  ")
    forensics = ROOT / "figures" / "forensics.json"
    if forensics.is_file():
        lines += ["", f"Forensics (`figures/forensics.json`, the book's chapter *Discrepancies and errata*): {json.loads(forensics.read_text())['conclusion']['sentence']}"]
    lines += ["", END]
    return "\n".join(lines)


def limits_block() -> str:
    """The input limits of the command line (``replication.budget.input_limits``) as a Markdown table."""
    from replication.budget import input_limits

    rows = ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |" for row in input_limits()]
    return "\n".join([LIMITS_START, "", "| input | limit | why |", "|---|---|---|", *rows, "", LIMITS_END])


def _replace(text: str, start: str, end: str, new: str) -> str:
    a, b = text.index(start), text.index(end) + len(end)
    return text[:a] + new + text[b:]


def render(readme: str, results: dict) -> str:
    return _replace(_replace(readme, START, END, block(results)), LIMITS_START, LIMITS_END, limits_block())


if __name__ == "__main__":
    results = json.loads(Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "figures" / "results.json").read_text())
    path = ROOT / "README.md"
    path.write_text(render(path.read_text(), results))
    print(f"updated the ledger summary in {path}")
