"""Write ``replication/data/declared.json`` from a results file: the declared status of every ledger row.

A maintainer's tool, run by hand after a reviewed change of the model, never by the build:
``python tools/declare.py figures/results.json``. Each ``deviates`` row records its reproduced value as
the reference that the tests and ``replicate check`` then hold tightly (relative tolerance by kind);
the same for the second column (the reading that reproduces the Note), under ``reading``.
Review the diff of the JSON before committing it: a status that flips is a finding, not a formality.
"""

import json
import sys
from pathlib import Path

RTOL = {"gamma_opt": 1e-4, "hinf": 1e-4, "level": 1e-4, "audit": 1e-5, "K": 5e-3, "claim": 1e-3}


def _entry(rid: str, status: str, value: float) -> dict:
    entry = {"status": status}
    if status == "deviates":
        entry["reference"] = value
        entry["rtol"] = RTOL.get(rid.split(".")[0], 1e-9)
    return entry


def main(path: str) -> None:
    rows = json.loads(Path(path).read_text())["ledger"]
    declared = {}
    for r in rows:
        entry = _entry(r["id"], r["status"], r["reproduced"])
        if "reading" in r:
            entry["reading"] = _entry(r["id"], r["reading_status"], r["reading_reproduced"])
        declared[r["id"]] = entry
    out = Path(__file__).resolve().parent.parent / "replication" / "data" / "declared.json"
    out.write_text(json.dumps(declared, indent=1, sort_keys=True) + "\n")
    print(f"wrote {len(declared)} declared statuses to {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures/results.json")
