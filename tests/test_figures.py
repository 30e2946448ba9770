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
