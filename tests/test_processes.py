"""`uvtool.processes`: children that die with their parent, signals that unwind."""

import os
import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux process semantics")

# a parent that forks a child calling die_with_parent, prints the child's pid, then waits
PARENT = """
import os, sys, time
import uvtool.processes as P
if sys.argv[1] == "watchdog":
    P._set_pdeathsig = lambda sig: False  # only the thread watching the parent's pid is left
parent = os.getpid()
pid = os.fork()
if pid == 0:
    P.die_with_parent(parent)
    while True:
        time.sleep(0.1)
print(pid, flush=True)
time.sleep(600)
"""


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            st = fh.read()
    except OSError:
        return False
    return st[st.rindex(")") + 2] != "Z"


@pytest.mark.parametrize("how", ["pdeathsig", "watchdog"])
def test_a_child_dies_when_its_parent_is_killed(how):
    proc = subprocess.Popen([sys.executable, "-c", PARENT, how], stdout=subprocess.PIPE, text=True)
    child = int(proc.stdout.readline())
    try:
        time.sleep(0.3)
        assert _alive(child)
        proc.kill()  # SIGKILL: the parent runs no code of its own any more
        proc.wait()
        t0 = time.monotonic()
        while _alive(child) and time.monotonic() - t0 < 5:
            time.sleep(0.05)
        assert not _alive(child)
    finally:
        if _alive(child):
            os.kill(child, signal.SIGKILL)


def test_terminate_on_signals_raises_in_the_main_thread_and_restores_the_handler():
    from uvtool.processes import Terminated, terminate_on_signals

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated) as exc, terminate_on_signals():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1)  # the handler runs at the next bytecode
    assert exc.value.signum == signal.SIGTERM and exc.value.exit_code == 143
    assert signal.getsignal(signal.SIGTERM) is before


def test_cpu_share_does_not_oversubscribe_under_make_or_batch(monkeypatch):
    """One process per command under ``make -j``, the CPUs split among batch's jobs, the
    variable first."""
    from uvtool.processes import MAX_DEFAULT_WORKERS, cpu_share

    monkeypatch.delenv("UVTOOL_WORKERS", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 16)
    monkeypatch.setenv("MAKEFLAGS", "")
    assert cpu_share() == MAX_DEFAULT_WORKERS and cpu_share(8) == 2 and cpu_share(32) == 1
    for flags in ("-j8 --jobserver-auth=fifo:/tmp/x", "k -j --jobserver-fds=3,4", "-j4"):
        monkeypatch.setenv("MAKEFLAGS", flags)
        assert cpu_share() == 1, flags
    monkeypatch.setenv("MAKEFLAGS", "k")  # make without -j: the command may use the cores
    assert cpu_share() == MAX_DEFAULT_WORKERS
    monkeypatch.setenv("UVTOOL_WORKERS", "3")
    assert cpu_share() == 3 and cpu_share(8) == 3
