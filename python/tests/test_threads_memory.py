"""The GIL is released during a batch (another thread makes progress), one Robot serves
several threads with identical results, and repeated calls do not grow memory."""

import threading
import time

import numpy as np

import rps3


def big_batch(robot, n):
    t = robot.trajectory()
    k = -(-n // len(t["t"]))
    return [np.ascontiguousarray(np.tile(t[key], (k, 1))[:n]) for key in ("X", "Xd", "Xdd")]


def test_gil_released_during_batch():
    robot = rps3.Robot.preset("zhang2018-regular")
    X, Xd, Xdd = big_batch(robot, 400_000)
    robot.inverse(X[:10], Xd[:10], Xdd[:10])  # build the solver first
    count = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            count[0] += 1

    th = threading.Thread(target=spin)
    th.start()
    time.sleep(0.05)
    before = count[0]
    t0 = time.perf_counter()
    r = robot.inverse(X, Xd, Xdd)
    wall = time.perf_counter() - t0
    during = count[0] - before
    stop.set()
    th.join()
    assert r.ok.all()
    # With the GIL held the spinning thread would not run at all during the call.
    assert during > 1000, (during, wall)


def test_threads_share_a_robot():
    robot = rps3.Robot.preset("zhang2018-regular")
    X, Xd, Xdd = big_batch(robot, 20_000)
    ref = robot.inverse(X, Xd, Xdd).tau
    out = [None] * 4

    def work(i):
        out[i] = robot.inverse(X, Xd, Xdd).tau

    ths = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    for o in out:
        assert np.array_equal(o, ref)


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def test_no_memory_growth():
    # 10^4 single-state calls per round on the regular robot (the fast path, ~µs each), an
    # error, and batches with failed samples on the near-singular robot (its samples take the
    # general path, ~0.25 ms each: a few batches are enough to exercise the failure records).
    robot = rps3.Robot.preset("zhang2018-regular")
    t = robot.trajectory()
    x, xd, xdd = t["X"][500], t["Xd"][500], t["Xdd"][500]
    bad = np.array([np.nan, 0.5, 1.0])
    hard = rps3.Robot.preset("zhang2018-near-singular")
    h = hard.trajectory()
    X, Xd, Xdd = h["X"][:10], h["Xd"][:10], h["Xdd"][:10]  # t = 0 jams

    def round_():
        for _ in range(10_000):
            r = robot.inverse(x, xd, xdd)
        robot.inverse(bad)
        for _ in range(20):
            r = hard.inverse(X, Xd, Xdd)
            _ = (r.tau, r.status, r.failures)
            assert not r.ok.all()
        return r

    round_()
    start = rss_bytes()
    for _ in range(3):
        round_()
    grown = rss_bytes() - start
    assert grown < 2 * 1024 * 1024, grown
