"""Ctrl-C raises KeyboardInterrupt in every long call; the GIL is released while C++ works;
progress reaches the callback, and an exception in the callback stops the work and propagates."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import fcgrasp

CHILD = textwrap.dedent("""
    import sys, time, fcgrasp
    kind = sys.argv[1]
    def progress(event):
        print("progress", event["step"], flush=True)
    try:
        if kind == "grasp":
            cloud = fcgrasp.load_source({"type": "torus", "count": 2000})
            fcgrasp.grasp(cloud, depth=5, stream="false", progress=progress)
        else:
            fcgrasp.run({"source": {"type": "torus", "count": 2000}, "grasp": {"depth": 5}},
                        progress=progress)
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("KeyboardInterrupt", time.monotonic(), flush=True)
        sys.exit(42)
""")


@pytest.mark.parametrize("kind", ["grasp", "run"])
def test_ctrl_c_raises_keyboard_interrupt(kind, tmp_path):
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    p = subprocess.Popen([sys.executable, str(script), kind], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    # Wait until the search reports progress (it is running in C++), then interrupt it.
    for line in p.stdout:
        if line.startswith("progress search"):
            break
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    rest = p.stdout.read()
    assert p.wait(timeout=120) == 42, rest
    assert "KeyboardInterrupt" in rest and "finished" not in rest
    stopped = float(rest.split("KeyboardInterrupt")[1].split()[0])
    print(f"{kind}: KeyboardInterrupt {stopped - sent:.3f} s after SIGINT")


def test_gil_is_released_during_the_search():
    cloud = fcgrasp.load_source({"type": "torus", "count": 600})
    done = threading.Event()
    ticks = 0

    def work():
        fcgrasp.grasp(cloud, depth=4, output_grasps=10)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    while not done.is_set():  # Python runs here only if the search does not hold the GIL
        ticks += 1
        time.sleep(0.001)
    t.join()
    assert ticks > 20


def test_progress_events_and_callback_errors():
    cloud = fcgrasp.load_source({"type": "torus", "count": 600})
    events = []
    fcgrasp.grasp(cloud, depth=4, output_grasps=10, progress=events.append)
    assert events and all(e["step"] == "search" for e in events)
    assert {"points", "grasps", "cells_fraction", "elapsed_s", "message"} <= set(events[0])

    class Stop(Exception):
        pass

    def fail(event):
        raise Stop(event["message"])

    with pytest.raises(Stop):
        fcgrasp.grasp(cloud, depth=4, stream="false", progress=fail)
    steps = []
    fcgrasp.run({"source": {"type": "torus", "count": 300}, "grasp": {"depth": 3}},
                progress=lambda e: steps.append(e["step"]))
    assert steps[0] == "source" and "grasp" in steps


def test_epsilon_and_force_closure_of_four_contacts():
    cloud = fcgrasp.load_source({"type": "torus", "count": 300})
    r = fcgrasp.grasp(cloud, depth=3, output_grasps=10)
    ref = r.to_dict()["torque_reference"]
    for k in range(len(r)):
        e = fcgrasp.epsilon(r.positions[k], r.normals[k], 10.0, ref["center"], ref["length"])
        assert e == pytest.approx(r.epsilon[k], rel=1e-12)
        fc = fcgrasp.force_closure(r.positions[k], r.normals[k], 10.0, ref["center"],
                                   ref["length"])
        assert fc["force_closure"] and fc["rank"] == 6 and fc["margin"] > 0
    assert fcgrasp.verify(r).all()
    doc = r.to_dict()
    # All four fingers pushing the same way cannot balance: not force closure.
    doc["grasps"][0]["normals"] = [[0.0, 0.0, 1.0]] * 4
    passed = fcgrasp.verify(doc)
    assert not passed[0] and passed[1:].all()
    assert fcgrasp.epsilon(r.positions[0], [[0, 0, 1]] * 4, 10.0, ref["center"],
                           ref["length"]) == 0.0
    assert not fcgrasp.force_closure(r.positions[0], [[0, 0, 1]] * 4)["force_closure"]
    with pytest.raises(ValueError, match="positions: has 3 rows"):
        fcgrasp.epsilon(r.positions[0][:3], r.normals[0][:3])
    with pytest.raises(ValueError, match="half_angle_deg"):
        fcgrasp.epsilon(r.positions[0], r.normals[0], 90)
