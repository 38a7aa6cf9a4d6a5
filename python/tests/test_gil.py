"""Long calls release the GIL: another Python thread keeps running during a polygon."""

from __future__ import annotations

import threading
import time

import stancekit as sk


def count_while(target):
    """Runs ``target`` in a thread; returns (loop iterations done here meanwhile, its seconds)."""
    seconds = []
    started = threading.Event()

    def work():
        started.set()
        t0 = time.perf_counter()
        target()
        seconds.append(time.perf_counter() - t0)

    worker = threading.Thread(target=work)
    n = 0
    worker.start()
    started.wait()
    while worker.is_alive():
        n += 1
    worker.join()
    return n, seconds[0]


def rate():
    """Iterations per second of the same loop, with nothing else running."""
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.05:
        n += 1
    return n / (time.perf_counter() - t0)


def test_threads_run_during_a_long_polygon(stairs):
    n, seconds = count_while(lambda: sk.stability_polygon(stairs, precision=1e-7, max_iterations=3000))
    # Holding the GIL for the whole call would leave this thread at most one switch interval
    # (5 ms) of the call; released, it runs through most of it.
    expected = rate() * seconds
    assert seconds > 0.05
    assert n > 0.2 * expected, (n, expected, seconds)


def test_threads_run_during_a_kappa_gamma(stairs):
    n, seconds = count_while(lambda: sk.kappa_gamma(stairs, "left_gripper", [0.1, 0.2, 0.3, 0.4, 0.5], precision=1e-6))
    assert n > 0.2 * rate() * seconds, (n, seconds)
