"""``--input ros2-joy``: sensor_msgs/Joy from a ROS 2 topic as PHAST's input."""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from phast.inputs.base import InputError, SourceError, TrialView
from phast.inputs.registry import SOURCES
from phast.interop.ros2 import INVALID_VALUE, JOY, JoyInput, Ros2Node, ZenohRouter, free_loopback_endpoint
from phast.interop.ros2.attachment import encode_attachment
from phast.interop.ros2.joy import JoySource
from phast.runtime.sources import make_source
from phast.scene import load_scene
from phast.tasks.registry import task_class

pytestmark = pytest.mark.ros2


def wait_until(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


@pytest.fixture
def router() -> Iterator[ZenohRouter]:
    with ZenohRouter([free_loopback_endpoint()]) as r:
        yield r


def view() -> TrialView:
    scene = load_scene()
    world = scene.build_world()
    return TrialView(world, task_class(scene)(scene, world), 0.01, 100)


def test_specs() -> None:
    assert "ros2-joy" in SOURCES
    src = make_source("ros2-joy")
    assert isinstance(src, JoySource) and src.topic == "/joy" and src.endpoint == "tcp/localhost:7447"
    src = make_source("ros2-joy:/spacenav/joy?axes=0,1,2,3,4,5&zenoh=tcp/127.0.0.1:7448&domain=3")
    assert isinstance(src, JoySource)
    assert (src.topic, src.endpoint, src.domain) == ("/spacenav/joy", "tcp/127.0.0.1:7448", 3)
    assert src.with_endpoint("tcp/127.0.0.1:9").endpoint == "tcp/127.0.0.1:9"
    for bad, why in [("ros2-joy:/a b", "contains"), ("ros2-joy:/joy?axes=1,2", "3 or 6"),
                     ("ros2-joy:/joy?axes=1,x,2", "not an axis number"),
                     ("ros2-joy:/joy?speed=2", "unknown option"),
                     ("ros2-joy:/joy?zenoh=nowhere", "not a Zenoh endpoint"),
                     ("ros2-joy:/joy?domain=999", "domain"), ("ros2-joy:/joy?axes", "key=value")]:
        with pytest.raises(SourceError, match=why):
            make_source(bad)


@pytest.mark.slow
def test_joy_messages_become_samples_and_bad_ones_are_counted(router: ZenohRouter) -> None:
    src = JoySource("/joy", axes=("1", "-0", "4"), endpoint=router.endpoint)
    src.start(view(), seed=0)
    driver = Ros2Node("joy_node", endpoint=router.endpoint)
    try:
        driver.require_router(5.0)
        pub = driver.publisher("/joy", JOY)
        time.sleep(0.3)
        pub.publish(JoyInput(0, (0.25, 0.5, 0.0, 0.0, -0.75), (0, 1)))
        pub.publish(JoyInput(0, (0.1,), ()))  # too few axes for the mapping
        payload = JOY.encode(JoyInput(0, (7.0, 0.0, 0.0, 0.0, 0.0), ()))
        payload = payload.replace(struct.pack("<f", 7.0), struct.pack("<f", math.inf))  # bypass the codec
        pub._publisher.put(payload, attachment=encode_attachment(9, time.time_ns(), pub.gid))
        pub.publish(JoyInput(0, (-1.0, 1.0, 0.0, 0.0, 1.0), ()))
        got: list = []
        assert wait_until(lambda: (got.extend(src.read(0.0)), len(got) >= 2)[1])
        assert [s[1] for s in got] == [(0.5, -0.25, -0.75), (1.0, 1.0, 1.0)]
        assert all(0.0 <= s[0] < 10.0 for s in got)  # seconds since the trial's start
        assert wait_until(lambda: src.counts()["received"] == 4)
        counts = src.counts()
        assert counts["accepted"] == 3 and counts["too_few_axes"] == 1
        assert counts["rejected"][INVALID_VALUE] == 1
        assert src.read(0.0) == []
    finally:
        driver.close()
        src.close()


def test_no_router_fails_the_input_clearly() -> None:
    endpoint = free_loopback_endpoint()
    src = JoySource(endpoint=endpoint)
    import phast.interop.ros2.joy as joy

    old, joy.CONNECT_TIMEOUT_S = joy.CONNECT_TIMEOUT_S, 0.2
    try:
        with pytest.raises(InputError, match=f"no Zenoh router at {endpoint}"):
            src.start(view(), seed=0)
    finally:
        joy.CONNECT_TIMEOUT_S = old


@pytest.mark.slow
def test_a_ros_joystick_drives_a_trial(router: ZenohRouter) -> None:
    pour = str(Path(__file__).resolve().parents[1] / "activities" / "pour.xml")
    run = subprocess.Popen([sys.executable, "-m", "phast", "run", pour, "--input", "ros2-joy:/joy",
                            "--zenoh", router.endpoint, "--duration", "3", "--json"],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    driver = Ros2Node("joy_node", endpoint=router.endpoint)
    try:
        driver.require_router(5.0)
        pub = driver.publisher("/joy", JOY)
        while run.poll() is None:  # the stick pushed half forward, as joy_node reports it
            pub.publish(JoyInput(time.time_ns(), (0.0, 0.5, 0.0, 0.0, 0.0), (0, 0)))
            time.sleep(0.02)
        out, err = run.communicate(timeout=30)
    finally:
        driver.close()
    assert run.returncode == 0, err
    result = json.loads(out)
    assert result["realtime"] and result["operator"] == "ros2-joy"
    assert result["counts"]["input"]["accepted"] >= 20
    assert result["rejected_inputs"] == 0
    assert result["path_m"] > 0.05  # the bottle moved
