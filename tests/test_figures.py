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
    """The Monte Carlo chapter's figure of the random deployment: one panel per measure, a median, a band and the fixed instant per design."""
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    from replication import figures

    scenario = json.loads((Path(__file__).resolve().parent.parent / "figures" / "montecarlo.json").read_text())["scenario"]
    fig = figures.scenario_figure(scenario, "as printed")
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in panels] == list(figures.SCENARIO_METRICS.values())
    assert fig.get_size_inches()[0] <= figures.BOOK_WIDTH
    for ax in panels:
        assert len(ax.lines) == 2 * len(scenario["designs"]) and len(ax.collections) == len(scenario["designs"])
    first, second = tmp_path / "a", tmp_path / "b"
    figures.save(fig, first)
    figures.save(figures.scenario_figure(scenario, "as printed"), second)
    assert first.with_suffix(".svg").read_bytes() == second.with_suffix(".svg").read_bytes()


def _smallest_text(fig) -> float:
    from matplotlib.text import Text

    return min(t.get_fontsize() for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip())


def test_the_books_figures_fit_its_width_with_readable_text():
    """Every figure the book draws is at most BOOK_WIDTH wide with no text under MIN_FONT (the browser test measures it as shown)."""
    import json
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from replication import benchmark_figures, figures, performance
    from replication.augmentation import augmented_plants
    from replication.parameters import MODES, default_parameters

    root = Path(__file__).resolve().parent.parent
    results = json.loads((root / "figures" / "results.json").read_text())
    study = json.loads((root / "figures" / "montecarlo.json").read_text())
    sweep = json.loads((root / "figures" / "sweeps" / "sweep-q12.json").read_text())
    params = default_parameters()
    gains = {n: d["K"] for n, d in results["designs"].items()}
    plants = dict(zip(MODES, augmented_plants(params)))
    responses = figures.closed_loop_responses(plants, gains, np.logspace(-2, 2, 50))
    norms = {m: {n: 1.0 for n in gains} for m in MODES}
    durations = {"a": results["simulation"]["durations"], "b": results["published_gains"]["simulation"]["durations"]}
    drawn = {
        "fig1a": figures.fig1a(params, title=None),
        "frequency": figures.frequency_figure(responses, norms, norms),
        "durations": figures.duration_figure(durations),
        "effort": figures.effort_ratio_figure({"a": {"0.1": 1.0, "0.2": 0.8}}, {"t": 0.75}, 0.1, 0.2, 0.1),
        "readings": figures.readings_figure(["x", "y"], [0.5, float("inf")], 0.01, {0}, 1),
        "montecarlo": figures.montecarlo_figure(study, title=""),
        "moments": figures.moments_figure(study["validation"]),
        "sweep": figures.sweep_figure(sweep),
        "poles": figures.poles_figure({m: np.array([-1 + 2j, -1 - 2j]) for m in MODES}, {m: np.array([1 + 1j]) for m in MODES}),
    }
    tables = performance.load_tables(root / "benchmarks" / "results")
    for name in ("engine", "corpus", "montecarlo", "sweeps", "stages"):
        if tables.get(name) is not None:
            drawn[f"benchmark {name}"] = getattr(benchmark_figures, f"{name}_figure")(tables[name])
    for name, fig in drawn.items():
        width = fig.get_size_inches()[0]
        assert width <= figures.BOOK_WIDTH + 1e-9, f"{name}: {width} in wide"
        assert _smallest_text(fig) >= figures.MIN_FONT, f"{name}: text of {_smallest_text(fig)} pt"
        plt.close(fig)


def test_svg_ids_do_not_depend_on_the_hashes_of_the_coordinates(tmp_path):
    """A figure's SVG names its clip paths and markers in order of appearance: ids hashed from other
    coordinates (another CPU's last bits) give the same file, and every reference resolves."""
    import re

    import matplotlib

    matplotlib.use("Agg")
    from replication import figures
    from replication.parameters import default_parameters

    figures.save(figures.fig1a(default_parameters()), tmp_path / "fig1a")
    svg = (tmp_path / "fig1a.svg").read_bytes()
    ids = re.findall(rb'id="([^"]+)"', svg)
    refs = set(re.findall(rb"url\(#([^)]+)\)", svg)) | set(re.findall(rb'href="#([^"]+)"', svg))
    assert refs and refs <= set(ids)
    hashed = [i for i in ids if re.fullmatch(rb"[a-z][0-9a-f]{10}", i)]
    assert hashed and all(i[1:] == b"%010d" % (k + 1) for k, i in enumerate(hashed))
    # the ids another machine's hashes would give: renamed consistently, the same file again
    other = {i: i[:1] + b"%010x" % (0xABCDEF0123 - k) for k, i in enumerate(hashed)}
    renamed = re.sub(rb"\b(" + b"|".join(map(re.escape, other)) + rb")\b", lambda m: other[m[1]], svg)
    assert renamed != svg
    assert figures.sequential_svg_ids(renamed) == svg
