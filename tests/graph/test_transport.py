"""The node processes' transports (kite_gu.graph.processes.TRANSPORTS) on real node processes:
``udp`` nodes map no shared memory and bind UDP on 127.0.0.1 only, and still meet each other
and this process's LOCALHOST participant; ``shm`` nodes map Fast DDS's shared-memory ports
(which shows the check sees them)."""

from __future__ import annotations

import os
import socket
import struct
from pathlib import Path

import pytest

from kite_gu.graph import processes as gp
from kite_gu.graph import topology
from kite_gu.graph.observe import Observer

NODES = ("estimator_node", "controller_node")


def _shm_ports(pid: int) -> set[str]:
    """The Fast DDS shared-memory port files process ``pid`` has mapped."""
    maps = Path(f"/proc/{pid}/maps").read_text().splitlines()
    return {line.split()[-1] for line in maps if "fastrtps_port" in line}


def _udp_addresses(pid: int) -> set[str]:
    """The local IPv4 addresses of process ``pid``'s UDP sockets."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = set()
    for line in Path(f"/proc/{pid}/net/udp").read_text().splitlines()[1:]:
        cols = line.split()
        if cols[9] in inodes:
            addr = cols[1].split(":")[0]
            out.add(socket.inet_ntoa(struct.pack("<I", int(addr, 16))))
    return out


@pytest.mark.parametrize("transport", ["shm", "udp"])
def test_the_nodes_fly_the_transport_they_are_given(tmp_path, ros_env, transport):
    env = gp.isolated_env(int(ros_env["ROS_DOMAIN_ID"]), transport=transport)
    with gp.Graph(tmp_path / "logs", env=env) as g, Observer("transport_test") as obs:
        for n in NODES:
            g.start_node(n, list(topology.LOCKSTEP_ARGS[n]))
        # the nodes' links, matched: udp meets udp, and this process's LOCALHOST participant
        # hears their diagnostics
        obs.wait_connected(NODES, timeout=60.0)
        pids = {n: g[n].pid for n in NODES}
        shm = {n: _shm_ports(p) for n, p in pids.items()}
        udp = {n: _udp_addresses(p) for n, p in pids.items()}
        codes = g.stop()
    assert set(codes.values()) <= {0, -15}, codes
    if transport == "udp":
        assert shm == dict.fromkeys(NODES, set())
        assert udp == dict.fromkeys(NODES, {"127.0.0.1"})
    else:
        assert all(shm.values()), shm  # the rmw's LOCALHOST maps its shared-memory ports
        assert all(udp[n] - {"127.0.0.1"} for n in NODES), udp  # ... and binds 0.0.0.0


def test_the_kill_probe_hears_each_new_writer(ros_env, capsys):
    """scripts/kill_probe.sh in small: three writers, each heard and then SIGKILLed."""
    from kite_gu.graph import kill_probe

    code = kill_probe.main(
        ["--transport", "udp", "--kills", "3", "--domain", ros_env["ROS_DOMAIN_ID"]]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    assert "done: 3 kills, 0 deaf, transport udp" in out


def test_the_kill_probe_refuses_bad_options(capsys):
    from kite_gu.graph import kill_probe

    assert kill_probe.main(["--minutes", "0"]) == 2
    assert kill_probe.main(["--domain", "150"]) == 2
    assert "--domain: expected 0-101, got 150" in capsys.readouterr().err
