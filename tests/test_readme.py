"""The README's ledger summary is generated, and current."""

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_summary_matches_committed_results():
    spec = importlib.util.spec_from_file_location("readme_summary", ROOT / "tools" / "readme_summary.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    readme = (ROOT / "README.md").read_text()
    results = json.loads((ROOT / "figures" / "results.json").read_text())
    assert mod.render(readme, results) == readme
    assert "make replicate" in readme and "make test" in readme
