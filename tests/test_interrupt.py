"""Interruption is an interruption: SIGINT/SIGTERM end a command with 130/143, one line, nothing written, no worker left."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import psutil
import pytest
from cli_helpers import in_process, one_line, snapshot

from replication import cli, files, interrupt


def _old_outputs(out):
    out.mkdir()
    (out / "results.json").write_text("the old results\n")
    (out / "fig1a.png").write_bytes(b"old figure")
    (out / "notes.txt").write_text("not ours\n")
    return snapshot(out)


def _descendants(proc: psutil.Process) -> set:
    try:
        return {c.pid for c in proc.children(recursive=True)}
    except psutil.NoSuchProcess:
        return set()


def _interrupt(tmp_path, argv, sig, early: bool = False, after: str | None = None):
    """Start a real command, send ``sig`` 0.3 s after the start or once its workers compute, check the promise.

    ``after``: a stage line to wait for before looking for the workers.
    """
    out = tmp_path / "out"
    before = _old_outputs(out)
    p = subprocess.Popen([sys.executable, "-m", "replication", *argv, "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc, seen = psutil.Process(p.pid), set()
    if early:
        time.sleep(0.3)
    else:
        for line in p.stdout if after else ():
            if line.startswith(after):
                break
        deadline = time.monotonic() + 120
        while not seen and time.monotonic() < deadline:
            seen |= _descendants(proc)
            time.sleep(0.05)
        assert seen, "the workers never started"
        time.sleep(0.5)
    seen |= _descendants(proc)
    p.send_signal(sig)
    sent = time.monotonic()
    _, err = p.communicate(timeout=300)
    assert p.returncode == 128 + sig, err  # on a failure, what the process printed says why
    assert err.splitlines()[-1] == f"error: interrupted by {signal.Signals(sig).name}; nothing written"
    if argv[0] != "sweep":  # sweep's progress bar shares stderr
        one_line(err)
    assert "Traceback" not in err
    assert snapshot(out) == before
    _, alive = psutil.wait_procs([psutil.Process(pid) for pid in seen if psutil.pid_exists(pid)], timeout=10)
    assert not alive, alive
    return time.monotonic() - sent


@pytest.mark.slow
def test_sigint_during_the_computation(tmp_path):
    _interrupt(tmp_path, ["run"], signal.SIGINT, after="[ 2]")


@pytest.mark.slow
def test_sigint_very_early(tmp_path):
    _interrupt(tmp_path, ["run"], signal.SIGINT, early=True)


@pytest.mark.slow
def test_sigterm_during_the_computation(tmp_path):
    _interrupt(tmp_path, ["run"], signal.SIGTERM, after="[ 2]")


@pytest.mark.slow
@pytest.mark.parametrize("argv", [["forensics", "--only", "as_printed,lx_behind,lx_cg,ca_q_Zq", "--workers", "2"], ["sweep", "--param", "q21", "--points", "6", "--jobs", "2"]])
def test_the_other_commands_stop_their_workers(tmp_path, argv):
    """Measured before: the forensics workers (forked with the parent's handlers) took SIGTERM for an interruption and went on."""
    assert _interrupt(tmp_path, argv, signal.SIGINT) < 30


SCS_SCRIPT = textwrap.dedent(
    """
    import sys
    from replication import interrupt
    with interrupt.deferred():  # as the command line imports
        import cvxpy as cp
        import numpy as np
        from replication import sdp
    sdp.SOLVER_OPTIONS["SCS"] = ({"eps_abs": 1e-14, "eps_rel": 1e-14, "max_iters": 8000},)  # a solve of a few seconds
    n = 40
    X = cp.Variable((n, n), symmetric=True)
    C = np.random.default_rng(0).standard_normal((n, n))
    problem = cp.Problem(cp.Minimize(cp.trace((C + C.T) @ X)), [X >> 0, cp.trace(X) == 1])
    with interrupt.handling():
        print("solving", flush=True)
        try:
            sdp.solve(problem, "test LMI", solvers=("SCS",))
        except interrupt.Interrupted as exc:
            print("interrupted", exc.signum, flush=True)
            sys.exit(exc.exit_status)
        except Exception as exc:
            print("failed", type(exc).__name__, flush=True)
            sys.exit(1)
        print("returned", flush=True)
    """
)


def test_scs_cannot_turn_ctrl_c_into_a_retried_result():
    """Measured before: SCS takes SIGINT ("Failure:interrupted"), cvxpy reports a solver error, sdp.solve retries, the run goes on."""
    p = subprocess.Popen([sys.executable, "-c", SCS_SCRIPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "solving"
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=120)
    assert p.returncode == 130, out
    assert out.strip() == f"interrupted {signal.SIGINT.value}" and "Failure:interrupted" not in out


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="needs Linux /proc")
def test_the_threads_imports_start_block_the_signals():
    """A process-directed signal goes to a thread that does not block it: none but the main thread may take SIGINT or SIGTERM."""
    script = textwrap.dedent(
        """
        import os, signal
        from replication import cli, interrupt
        cli.build_parser()
        interrupt.load_threaded_libraries()  # as the command line does before a command
        import numpy, scipy.linalg, cvxpy, control
        me = os.getpid()
        for t in os.listdir("/proc/self/task"):
            line = next(l for l in open(f"/proc/self/task/{t}/status") if l.startswith("SigBlk"))
            mask = int(line.split()[1], 16)
            print(int(t) == me, all(mask >> (s - 1) & 1 for s in (signal.SIGINT, signal.SIGTERM)))
        """
    )
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}  # as the console script runs
    lines = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True).stdout.split("\n")
    threads = [line.split() for line in lines if line]
    assert ["True", "False"] in threads
    assert all(blocked == "True" for main, blocked in threads if main == "False")


def _kill_main():
    signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)


def test_output_set_replaces_as_one_set(tmp_path):
    out = tmp_path / "out"
    _old_outputs(out)
    with files.output_set(out, ("results.json", "fig1a.png")) as new:
        (new / "results.json").write_text("new")
        (new / "fig1a.png").write_text("new figure")
    assert sorted(p.name for p in out.iterdir()) == ["fig1a.png", "notes.txt", "results.json"]
    assert (out / "results.json").read_text() == "new" and (out / "notes.txt").read_text() == "not ours\n"


@pytest.mark.parametrize("staged", [True, False])
def test_output_set_is_not_touched_by_an_error(tmp_path, staged):
    out = tmp_path / "out"
    before = _old_outputs(out)
    with pytest.raises(RuntimeError), files.output_set(out, ("results.json", "fig1a.png", "new.svg"), staged=staged) as target:
        (target / "results.json").write_text("half written")
        (target / "new.svg").write_text("new")
        raise RuntimeError("the figures failed")
    assert snapshot(out) == before
    with pytest.raises(FileNotFoundError), files.output_set(tmp_path / "a" / "b", ("x.json",)):
        pass  # the block wrote nothing: the set is incomplete
    assert not (tmp_path / "a").exists()


def test_output_set_rolls_back_on_a_signal_inside(tmp_path):
    out = tmp_path / "out"
    before = _old_outputs(out)
    with interrupt.handling():
        with pytest.raises(interrupt.Interrupted), files.output_set(out, ("results.json",)) as new:
            (new / "results.json").write_text("new")
            _kill_main()
            time.sleep(1)  # the handler raises here
    assert snapshot(out) == before


def test_output_set_rolls_back_on_a_signal_during_the_switch(tmp_path, monkeypatch):
    """A signal that arrives while the files are moved in (signals held) undoes the switch."""
    out = tmp_path / "out"
    before = _old_outputs(out)
    moves = []
    real = os.replace

    def replace(src, dst):
        real(src, dst)
        moves.append(dst)
        if len(moves) == 1:
            _kill_main()

    monkeypatch.setattr(files.os, "replace", replace)
    with interrupt.handling():
        with pytest.raises(interrupt.Interrupted), files.output_set(out, ("results.json", "fig1a.png")) as new:
            (new / "results.json").write_text("new")
            (new / "fig1a.png").write_text("new figure")
    assert len(moves) > 2  # moved in, then back
    assert snapshot(out) == before


def test_a_swallowed_interrupt_never_exits_0(monkeypatch):
    """A library that catches KeyboardInterrupt and carries on does not make an interrupted command succeed."""

    def swallowing(args):
        try:
            _kill_main()
            time.sleep(1)
        except KeyboardInterrupt:
            pass
        return 0

    monkeypatch.setitem(cli.COMMANDS, "check", swallowing)
    status, _, err = in_process("check")
    assert status == 130
    one_line(err, "interrupted by SIGINT")


def _sleep():
    time.sleep(30)


def test_a_process_forked_during_a_command_dies_of_sigterm():
    """A worker forked with the command's handlers would take SIGTERM for an interruption of its own and carry on."""
    import multiprocessing

    with interrupt.handling():
        child = multiprocessing.get_context("fork").Process(target=_sleep)
        child.start()
        try:
            time.sleep(0.2)
            os.kill(child.pid, signal.SIGINT)  # ignored: the parent decides
            time.sleep(0.2)
            assert child.is_alive()
            child.terminate()
            child.join(5)
        finally:
            child.kill()
    assert child.exitcode == -signal.SIGTERM
