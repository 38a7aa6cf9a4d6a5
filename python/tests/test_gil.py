"""Long calls release the GIL: another Python thread keeps running during a polygon."""

from __future__ import annotations

import threading
import time

import pytest
import stancekit as sk
from conftest import ASSETS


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


def repeated(call, at_least=0.6):
    """``call`` again and again for at least ``at_least`` seconds: each call is a fraction of a
    second, so a call holding the GIL would leave this thread only the moments between calls
    (about one switch interval each), well under the tenth ``check`` asks for."""

    def run():
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < at_least:
            call()

    return run


def check(n, seconds):
    # Holding the GIL for the whole call would leave this thread about one switch interval
    # (5 ms) of it; released, this thread runs alongside, even on a loaded machine.
    assert seconds > 0.2, "the call is too short to tell"
    assert n > rate() * max(0.05, 0.1 * seconds), (n, seconds)


@pytest.fixture
def ladder():
    return sk.Stance.from_file(ASSETS / "stances" / "ladder_two_grippers.toml")


def test_threads_run_during_long_polygons(ladder):
    # Six force-limited polygons of the ladder at the finest precision: one call of about 0.2 s,
    # repeated for 0.6 s.
    name = ladder.contact_names[-1]
    gammas = [0.2, 0.35, 0.5, 0.65, 0.8, 1.0]

    def polygons():
        sk.force_limited_polygons(ladder, name, gammas, precision=1e-6, max_iterations=3000)

    check(*count_while(repeated(polygons)))


def test_threads_run_during_a_kappa_gamma(ladder):
    # Nineteen force fractions at 1e-6 m^2: about 0.2 s a call, repeated for 0.6 s (a single call
    # became too short to tell as the polygons got faster).
    name = ladder.contact_names[-1]
    gammas = [0.05 * k for k in range(1, 20)]
    check(*count_while(repeated(lambda: sk.kappa_gamma(ladder, name, gammas, precision=1e-6))))
