"""Ctrl-C and other signals during a long solve: a Python exception, soon;
never a Rust panic."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

import uavcj

LONG = "line-64v64"  # an exact solve of several seconds


def test_ctrl_c_stops_a_long_solve_and_the_next_solve_works():
    uavcj.Game(LONG)  # built (and cached) before the clock starts
    timer = threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT))
    started = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        uavcj.solve(LONG)
    interrupted = time.perf_counter() - started
    timer.join()
    # The same solve, uninterrupted, in this process.
    started = time.perf_counter()
    s = uavcj.solve(LONG)
    full = time.perf_counter() - started
    assert s["steps"] > 0 and s["value_s0"] > 0
    assert interrupted < 0.5 * full, (interrupted, full)


def test_a_signal_during_the_first_solve_is_a_python_exception():
    # A fresh interpreter, so that this solve is its first use of numpy
    # from Rust; the handler raises while the solve runs.
    code = f"""
import signal, sys, uavcj
class Alarm(Exception):
    pass
def on_alarm(*_):
    raise Alarm()
signal.signal(signal.SIGALRM, on_alarm)
signal.setitimer(signal.ITIMER_REAL, 0.3)
try:
    uavcj.solve({LONG!r})
except Alarm:
    print("alarm")
signal.setitimer(signal.ITIMER_REAL, 0)
print(uavcj.solve("2v2-toy")["steps"])
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["alarm", "5"], out.stdout + out.stderr
    assert "PanicException" not in out.stderr
