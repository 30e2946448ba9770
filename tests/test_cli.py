"""The command line: outputs, determinism, and one clear error for bad input."""

import json
import subprocess
import sys

import pytest

OUTPUTS = {"results.json", "ledger.csv", "ledger.md", "timings.json"} | {f"fig1{c}.{e}" for c in "abc" for e in ("png", "svg")}


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "replication", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    ra, rb = run("run", "--out", str(a)), run("run", "--out", str(b))
    assert ra.returncode == 0, ra.stderr
    assert rb.returncode == 0, rb.stderr
    return a, b, ra


def test_run_writes_every_output_and_reports_stages(two_runs):
    a, _, ra = two_runs
    assert {p.name for p in a.iterdir()} == OUTPUTS
    assert ra.stdout.count(" s\n") >= 8
    results = json.loads((a / "results.json").read_text())
    for key in ("plant", "open_loop_poles", "designs", "deterministic_hinf", "stochastic_level", "published_gains", "ledger", "verification"):
        assert key in results
    assert set(results["plant"]["folded"]) == {"A", "B", "G", "L", "D"}
    assert len(results["designs"]["MJC"]["K"]["open"]) == 4
    timings = json.loads((a / "timings.json").read_text())
    assert "design MJC (IV)" in timings


def test_two_runs_are_byte_identical(two_runs):
    a, b, _ = two_runs
    for name in sorted(OUTPUTS - {"timings.json"}):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


def test_check_passes_on_a_fresh_run(two_runs):
    a, _, _ = two_runs
    r = run("check", "--results", str(a / "results.json"))
    assert r.returncode == 0, r.stdout + r.stderr


def test_check_fails_on_a_tampered_result(two_runs, tmp_path):
    a, _, _ = two_runs
    results = json.loads((a / "results.json").read_text())
    row = next(r for r in results["ledger"] if r["id"] == "gamma_opt.SDH.open")
    row["reproduced"] *= 1.001
    path = tmp_path / "results.json"
    path.write_text(json.dumps(results))
    r = run("check", "--results", str(path))
    assert r.returncode == 1 and "gamma_opt.SDH.open" in r.stderr


@pytest.mark.parametrize(
    "config, name",
    [
        ("Q = [[-1.0, 1.0], [0.01, -0.02]]\n", "Q:"),
        ("Q = [[-1.0, 1.0], [-0.01, 0.01]]\n", "Q:"),
        ("Q = [[-1.0, 1.0, 0.0]]\n", "Q:"),
        ("rho = 0\n", "rho:"),
        ("tau = -0.1\n", "tau:"),
        ("gamma = 3\n", "gamma:"),
        ("[folded]\nZx = 1.0\n", "folded.Zx:"),
        ("beta = = 2\n", "TOML syntax error"),
        ("[reading]\ncommand_sign = 'up'\n", "reading.command_sign:"),
    ],
)
def test_bad_config_one_line_exit_2_nothing_written(tmp_path, config, name):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(config)
    out = tmp_path / "out"
    r = run("run", "--out", str(out), "--config", str(cfg))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in r.stderr
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.toml"]


def test_missing_config_file(tmp_path):
    r = run("run", "--out", str(tmp_path / "out"), "--config", str(tmp_path / "nope.toml"))
    assert r.returncode == 2 and "nope.toml" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_missing_results_file(tmp_path):
    r = run("check", "--results", str(tmp_path / "none.json"))
    assert r.returncode == 2 and "none.json" in r.stderr
