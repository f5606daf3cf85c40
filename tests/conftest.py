"""Fixtures of the multi-node tests.

* every test gets its own ROS_DOMAIN_ID (an flock-reserved id, see fd_bringup.procs), the
  localhost-only Fast DDS profile and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST;
* ``launch`` starts node executables as real processes, exactly as ``ros2 run`` would, and
  stops every one of them when the test ends, pass or fail;
* ``probe`` observes topics from a private rclpy Context in the test process;
* ``ctx`` is an initialised private rclpy Context on the test's domain, for nodes built
  in-process whose callbacks a test calls directly.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from fd_bringup.probe import Probe

from fd_bringup import procs


@pytest.fixture
def domain():
    d = procs.allocate_domain()
    old = os.environ.get('ROS_DOMAIN_ID')
    os.environ.update(procs.ros_env(d))
    yield d
    procs.release_domain(d)
    if old is not None:
        os.environ['ROS_DOMAIN_ID'] = old


@pytest.fixture
def launch(domain, tmp_path: Path):
    started: list[procs.NodeProcess] = []

    def _launch(name: str, pkg: str, exe: str, ros_args: list[str] | None = None,
                extra_args: list[str] | None = None) -> procs.NodeProcess:
        p = procs.NodeProcess(name, pkg, exe, ros_args, env=procs.ros_env(domain),
                              log_dir=tmp_path / 'logs', extra_args=extra_args)
        started.append(p.start())
        return p

    yield _launch
    for p in started:
        p.stop(timeout=5.0)


@pytest.fixture
def probe(domain):
    p = Probe(domain)
    yield p
    p.close()


@pytest.fixture
def ctx(domain):
    import rclpy
    c = rclpy.Context()
    rclpy.init(context=c, domain_id=domain)
    yield c
    rclpy.try_shutdown(context=c)
