"""The figures: drawn and saved under the package's settings, which they leave as they found them."""

import subprocess
import sys


def test_figures_leave_the_global_matplotlib_settings_alone():
    code = (
        "import matplotlib\n"
        "matplotlib.use('Agg')\n"
        "import matplotlib.pyplot as plt\n"
        "before = dict(plt.rcParams)\n"
        "from replication import figures\n"
        "from replication.parameters import default_parameters\n"
        "assert dict(plt.rcParams) == before, 'import'\n"
        "fig = figures.fig1a(default_parameters())\n"
        "assert fig.dpi == figures.MATPLOTLIB_RC['figure.dpi']\n"
        "assert dict(plt.rcParams) == before, 'drawing'\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_scenario_figure_draws_every_measure_per_design_reproducibly(tmp_path):
    """Chapter 12's figure of the random deployment: one panel per measure, a median, a band and the fixed instant per design."""
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    from replication import figures

    scenario = json.loads((Path(__file__).resolve().parent.parent / "figures" / "montecarlo.json").read_text())["scenario"]
    fig = figures.scenario_figure(scenario, "as printed")
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == list(figures.SCENARIO_METRICS.values())
    for ax in panels:
        assert len(ax.lines) == 2 * len(scenario["designs"]) and len(ax.collections) == len(scenario["designs"])
    first, second = tmp_path / "a", tmp_path / "b"
    figures.save(fig, first)
    figures.save(figures.scenario_figure(scenario, "as printed"), second)
    assert first.with_suffix(".svg").read_bytes() == second.with_suffix(".svg").read_bytes()
