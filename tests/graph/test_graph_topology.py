"""The launcher's topology table (kite_gu.graph.topology) against the endpoints the running
nodes really create: the one definition the graph is waited on must not drift from the nodes.
The graph is started in a namespace, so a topic a node names absolutely shows up too."""

from __future__ import annotations

import time

import pytest

from kite_gu.graph import topology
from kite_gu.graph.observe import Observer
from kite_gu.graph.processes import Graph
from kite_gu.ros import interface as itf

pytestmark = [pytest.mark.integration, pytest.mark.slow]

NS = "/gu7"
INFRA = {"/rosout", "/parameter_events", f"{NS}/clock"}
"""what every node has (/clock, remapped into the namespace: the nodes on sim time; it is not
part of the wiring)"""


def _endpoints(obs: Observer, name: str) -> tuple[set[str], set[str]]:
    """The node's topics as the observer sees them (none while its name is not known yet:
    a node's name reaches the other participants a moment after its endpoints can)."""
    from rclpy._rclpy_pybind11 import NodeNameNonExistentError

    try:
        pubs = {t for t, _ in obs.node.get_publisher_names_and_types_by_node(name, NS)}
        return pubs - INFRA, _topics(obs, name) - INFRA
    except NodeNameNonExistentError:
        return set(), set()


def _topics(obs: Observer, name: str) -> set[str]:
    """All the topics the node subscribes, /clock included."""
    return {t for t, _ in obs.node.get_subscriber_names_and_types_by_node(name, NS)}


def _tables(name: str) -> tuple[set[str], set[str]]:
    def names(ts):
        return {itf.qualified(t, NS) for t in ts} - INFRA

    return names(topology.PUBLISHES[name]), names(topology.SUBSCRIBES[name])


def test_the_tables_are_what_the_nodes_create(tmp_path, ros_env):
    """In the namespace NS (as ``full_cycle.sh --namespace`` starts them): every node's
    endpoints are the tables' names under NS, the global ones as they are."""
    nodes = ("recorder_node", "estimator_node", "controller_node", "reeling_node", "sim_node")
    nodes += ("viz_node",)
    args = itf.namespace_args(NS)
    with (
        Graph(tmp_path / "logs", env=ros_env, node_args=args) as g,
        Observer("topology_test") as obs,
    ):
        g.start_node("recorder_node", ["-p", f"output:={tmp_path / 'bag'}"])
        for n in nodes[1:4]:
            g.start_node(n, list(topology.LOCKSTEP_ARGS[n]))
        g.start_node("viz_node")
        g.start_node("sim_node", ["-p", "sim.startup_subscribers:=3"])
        obs.wait_connected(nodes, timeout=60.0, namespace=NS)
        # until every node's endpoints are seen (the recorder subscribes a topic once it sees
        # its publisher, the sim's last), then they must be the tables' exactly
        end = time.monotonic() + 60.0
        while time.monotonic() < end:
            seen = {n: _endpoints(obs, n) for n in nodes}
            if all(seen[n][0] >= _tables(n)[0] and seen[n][1] >= _tables(n)[1] for n in nodes):
                break
            time.sleep(0.1)
        for n in nodes:
            assert _endpoints(obs, n) == _tables(n), n

        # /clock: the nodes the launcher counts for sim_node's start (sim.startup_clock_
        # subscribers) are the ones that subscribe it, no more, no fewer (the observer may see
        # the recorder's, made once it sees sim_node's /clock, a moment later)
        def on_clock():
            return {n for n in nodes if f"{NS}/clock" in _topics(obs, n)}

        end = time.monotonic() + 10.0
        while on_clock() != set(topology.CLOCK_SUBSCRIBERS) and time.monotonic() < end:
            time.sleep(0.1)
        assert on_clock() == set(topology.CLOCK_SUBSCRIBERS), on_clock()
        assert topology.clock_subscribers(nodes) == len(on_clock())
        assert {n: g[n].running() for n in nodes} == dict.fromkeys(nodes, True)
        codes = g.stop(last=["recorder_node"])
    assert set(codes.values()) <= {0, -15}, codes


def test_links_count_both_sides():
    links = topology.links(["recorder_node", "controller_node", "estimator_node"])
    # estimator -> recorder; the controller takes estimates only once sim_node takes its
    # commands (its lockstep input), so without sim_node it is not waited for
    assert links["/estimator/estimate"] == (1, 1)
    with_sim = topology.links(["recorder_node", "controller_node", "estimator_node", "sim_node"])
    assert with_sim["/estimator/estimate"] == (1, 2)  # ... and the controller
    assert with_sim["/gu/line_angles"] == (1, 2)  # sim -> estimator, recorder
    assert links["/controller/phase"] == (1, 2)  # controller -> estimator, recorder
    assert links["/diagnostics"] == (3, 1)  # the recorder reports its own state too
    assert "/gu/line_angles" not in links  # no sim: nobody publishes it
    only = topology.links(
        ["recorder_node", "controller_node"], subscribes={"recorder_node": ["/gu/steering_cmd"]}
    )
    assert only == {"/gu/steering_cmd": (1, 1)}
    with pytest.raises(KeyError):
        topology.links(["no_such_node"])


def test_the_view_reads_no_truth():
    """viz_node draws from the ground unit's topics only, never the simulator's /sim/*."""
    assert topology.SUBSCRIBES["viz_node"]
    assert not [t for t in topology.SUBSCRIBES["viz_node"] if t.startswith("/sim/")]


def test_matches_are_each_writers_subscriptions():
    """Each publisher of a linked topic must match every subscription of the started nodes,
    plus the extra ones (probes); topics nobody started subscribes are not waited on."""
    m = topology.matches(
        ["recorder_node", "controller_node", "estimator_node", "viz_node"],
        extra={"/gu/steering_cmd": 2},
    )
    assert m["estimator_node"]["/estimator/estimate"] == 2  # recorder, viz
    assert m["controller_node"]["/controller/phase"] == 3  # estimator, viz, recorder
    assert m["controller_node"]["/gu/steering_cmd"] == 3  # recorder and the two extra
    assert m["viz_node"] == {"/viz/markers": 1, "/diagnostics": 1}
    assert m["recorder_node"] == {"/diagnostics": 1}
    assert "/estimator/estimate" not in topology.matches(["estimator_node"]).get(
        "estimator_node", {}
    )


def test_the_observer_waits_for_the_writers_matches(tmp_path, ros_env):
    """A node reports its writers' matched subscriptions on /diagnostics as they change, and
    the observer waits on them: the estimate's writer with no subscription is named as not
    matched, then matched once one is made (the graph showing a subscription is not enough:
    the writer sends to it only once it has matched it)."""
    from sensor_msgs.msg import JointState

    from kite_gu.graph.observe import NotConnected

    want = {"estimator_node": {"/estimator/estimate": 1}}
    with Graph(tmp_path / "logs", env=ros_env) as g, Observer("matched_test") as obs:
        g.start_node("estimator_node")
        with pytest.raises(NotConnected, match="estimator_node /estimator/estimate"):
            obs.wait_for({itf.DIAGNOSTICS: (1, 1)}, 5.0, want)
        assert obs.unmatched(want) == {
            "estimator_node /estimator/estimate": "matched subscriptions 0/1"
        }
        obs.node.create_subscription(JointState, "/estimator/estimate", lambda _m: None, 10)
        obs.wait_for({}, 30.0, want)
        assert obs.unmatched(want) == {}
        assert set(g.stop().values()) <= {0, -15}


def test_a_match_count_is_sure_only_when_every_subscription_is_wanted():
    """The estimate writer's wanted count with the viewer: recorder and viewer without
    sim_node (so 2 of 2 may be the recorder and the controller, whose subscription comes with
    sim_node), all three with it; what full_cycle and the observer wait for."""
    base = ["recorder_node", "estimator_node", "controller_node", "viz_node"]
    assert topology.matches(base)["estimator_node"][itf.ESTIMATE] == 2
    assert topology.matches([*base, "sim_node"])["estimator_node"][itf.ESTIMATE] == 3


def test_the_observer_counts_its_own_diagnostics_subscription():
    """Each node's /diagnostics writer must match the recorder's subscription and this
    observer's: 1 of 1 could have been the observer alone."""
    from types import SimpleNamespace

    seen = {}

    def wait_for(want, timeout, matched, namespace):
        seen.update(want=want, matched=matched)

    fake = SimpleNamespace(wait_for=wait_for)
    Observer.wait_connected(fake, ["recorder_node", "estimator_node"], 1.0)
    assert seen["want"][itf.DIAGNOSTICS] == (2, 2)  # estimator, recorder; recorder, observer
    assert seen["matched"]["estimator_node"][itf.DIAGNOSTICS] == 2
    Observer.wait_connected(fake, ["estimator_node"], 1.0)  # no recorder: the observer only
    assert seen["want"][itf.DIAGNOSTICS] == (0, 1)
    assert seen["matched"]["estimator_node"][itf.DIAGNOSTICS] == 1


def test_full_cycle_waits_with_sim_node_among_the_nodes(tmp_path, monkeypatch):
    """full_cycle starts sim_node before it waits, so it waits for sim_node's links too (the
    controller's estimate subscription among them); here the wait is cut short at once."""
    from kite_gu.graph import full_cycle

    asked = []

    class Cut:
        name = "monitor"

        def __init__(self, _g, *, connect, **_kw):
            asked.append(list(connect))
            self.why = "cut short"

        def wait_connected(self):
            return False

    monkeypatch.setattr(full_cycle, "MonitorProcess", Cut)
    args = full_cycle.parser().parse_args(["--viz", "--out", str(tmp_path / "run")])
    sc, out = full_cycle.resolve(args)
    out = full_cycle.write_run(sc, out)
    res = full_cycle.run(sc, out, full_cycle.Options.from_args(args), say=lambda _t: None)
    assert res.monitor == 6  # the nodes did not come up: stopped
    assert len(asked) == 1 and "sim_node" in asked[0] and "viz_node" in asked[0], asked


def test_full_cycle_stops_sim_node_first_then_the_nodes_then_its_monitor(tmp_path, monkeypatch):
    """The end of a run: sim_node STOP_SETTLE_S before the other nodes (in lockstep too: the
    step the run ended at is answered before the nodes answering it stop), the recorder last
    of the nodes, the monitor's process after all of them (its teardown bounded)."""
    from kite_gu.graph import full_cycle

    calls: list = []

    class FakeGraph:
        def __init__(self, *_a, **_kw):
            self.procs: dict = {}

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return None

        def start_node(self, name, *_a, **_kw):
            self.procs[name] = None

        def start(self, name, *_a, **_kw):
            self.procs[name] = None

        def stop(self, names=None, **kw):
            calls.append(("stop", sorted(names), kw))
            return {}

    class FakeMonitor:
        name = "monitor"
        progress = full_cycle.Progress(sim_t=2.0)
        sim_rtf = 1.0

        def __init__(self, g, **_kw):
            g.procs[self.name] = None

        def wait_connected(self):
            return True

        def run(self):
            return 3

        def finish(self):
            calls.append(("finish",))

    monkeypatch.setattr(full_cycle, "Graph", FakeGraph)
    monkeypatch.setattr(full_cycle, "MonitorProcess", FakeMonitor)
    args = full_cycle.parser().parse_args(["--no-record", "--out", str(tmp_path / "run")])
    sc, out = full_cycle.resolve(args)
    out = full_cycle.write_run(sc, out)
    res = full_cycle.run(sc, out, full_cycle.Options.from_args(args), say=lambda _t: None)
    assert res.monitor == 3
    assert sc.params.sim.mode == "lockstep"
    stop, finish = calls
    assert stop[0] == "stop" and "monitor" not in stop[1] and "sim_node" in stop[1]
    assert stop[2]["source"] == ["sim_node"] and stop[2]["settle"] == full_cycle.STOP_SETTLE_S
    assert finish == ("finish",)
