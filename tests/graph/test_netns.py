"""The graph split over two network namespaces joined by a veth pair (scripts/netns_split.sh):
discovery through static peers only, the link cut for two seconds during the flight; the
simulator reports the missing commands, the controller goes safe, both recover, and the
namespaces are gone afterwards, also when the run is interrupted."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "netns_split.sh"
CUT = 2.0

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def _netns_unavailable() -> str:
    """Why network namespaces cannot be made here ('' when they can)."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "no 'ip' command (iproute2)"
    name = f"kcheck{os.getpid()}{uuid.uuid4().hex[:4]}"
    made = subprocess.run(["ip", "netns", "add", name], capture_output=True, text=True)
    if made.returncode != 0:
        return f"'ip netns add' fails here: {made.stderr.strip()}"
    subprocess.run(["ip", "netns", "delete", name], capture_output=True)
    return ""


_WHY = _netns_unavailable()
if _WHY:
    pytestmark.append(pytest.mark.skip(reason=_WHY))


def _namespaces() -> str:
    return subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout


def _leftover_processes(marker: str) -> list[str]:
    """Processes whose command line names ``marker`` (the run's unique output directory)."""
    found = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit() or int(p.name) == os.getpid():
            continue
        try:
            cmd = (p / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if marker in cmd:
            found.append(f"{p.name}: {cmd[:200]}")
    return found


PROFILE = ROOT / "scripts" / "fastdds_cross_host.xml"


# Fast DDS as it comes is flown too with KITE_NETNS_ALL=1 (the suite keeps to the documented
# cross-host profile to stay short).
VARIANTS = ["default", "heartbeat_profile"] if os.environ.get("KITE_NETNS_ALL") else [
    "heartbeat_profile"
]  # fmt: skip


@pytest.fixture(scope="module", params=VARIANTS)
def split(request, tmp_path_factory):
    """One short cycle (line 50 -> 90 m) with the link cut at sim t = 20 s, with the
    documented cross-host profile (writer heartbeat every 0.1 s) and, with KITE_NETNS_ALL=1,
    Fast DDS as it comes."""
    out = tmp_path_factory.mktemp(request.param)
    cmd = ["bash", str(SCRIPT), "--out", str(out), "--cycles", "1", "--cut-at", "20",
           "--cut-duration", str(CUT), "--set", "control.supervisor.max_length=90"]  # fmt: skip
    if request.param == "heartbeat_profile":
        cmd += ["--fastdds-profile", str(PROFILE)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        log, _ = proc.communicate(timeout=900)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGTERM)
        log, _ = proc.communicate(timeout=60)
    report = out / "report.json"
    rep = json.loads(report.read_text()) if report.exists() else {}
    return request.param, proc, out, log, rep


def test_the_split_run_completes_its_cycle(split):
    _, proc, out, log, rep = split
    assert proc.returncode == 0, log[-4000:]
    m = json.loads((out / "metrics.json").read_text())
    assert m["complete_cycles"] >= 1, m
    assert m["within_safety_bounds"], m
    assert "phase done" in log


def test_discovery_across_the_link_by_static_peers(split):
    _, _, out, log, rep = split
    d = rep["discovery"]
    # a fresh participant in ctl found the recorder in gu, and the gu probe the ctl nodes
    assert "recorder_node" in d["ctl_probe"]["node_seen_after_s"], d
    for node in ("estimator_node", "controller_node", "reeling_node"):
        assert node in d["gu_probe"]["node_seen_after_s"], d
    assert "LOCALHOST + static peer" in log


def test_the_cut_stops_the_traffic_both_ways(split):
    _, _, _, _, rep = split
    assert rep["cut"]["duration"] >= CUT
    gu, ctl = rep["flow"]["gu_side"], rep["flow"]["ctl_side"]
    # no shared-memory or other path around the veth: each stream stops for about the cut
    for side, topic in ((gu, "/gu/steering_cmd"), (gu, "/gu/main_drum_cmd"), (ctl, "/clock")):
        assert topic in side, rep["flow"]
        assert side[topic]["len"] >= 0.75 * CUT, (topic, side[topic])


def test_the_simulator_reports_missed_commands(split):
    _, _, out, _, rep = split
    s = rep["sim_node"]
    assert s["missed_since_cut"] >= 1, s
    # which command stream misses first depends on what crossed the link before the cut: a
    # fresh-clone run (fae9361) saw the steering command of the cut's step arrive and only the
    # main drum's miss (missed_steering_cmd 0, missed_main_drum_cmd 1)
    end = s["at_end"]
    assert end["missed_steering_cmd"] + end["missed_main_drum_cmd"] >= 1, s
    m = json.loads((out / "metrics.json").read_text())
    assert m["missed_deadlines"] >= 1


def test_the_controller_goes_safe_and_resumes(split):
    _, _, _, _, rep = split
    c = rep["controller"]
    assert c["safe_after_down"] is not None, c["phases"]
    assert c["resumed_phase"] == "traction", c["phases"]
    assert int(c["counters_at_end"]["input_lost_estimator_estimate"]) >= 1, c
    assert int(c["counters_at_end"]["input_back_estimator_estimate"]) >= 1, c


def test_commands_and_samples_flow_again_after_the_cut(split):
    _, _, _, _, rep = split
    gu, ctl = rep["flow"]["gu_side"], rep["flow"]["ctl_side"]
    for side, topic in ((gu, "/gu/steering_cmd"), (gu, "/gu/main_drum_cmd"), (ctl, "/clock")):
        back = side[topic]["resumed_after_up"]
        # Fast DDS repairs lost reliable samples at the writer's next heartbeat (3 s by default)
        assert back is not None and back < 10.0, (topic, side[topic])
    s = rep["sim_node"]
    assert s["sim_time_at_end"] > s["sim_time_at_cut"] + 40.0, s  # the short cycle ends at ~67 s
    # after the recovery no further deadline was missed
    assert s["missed_after_recovery"] == 0, s


def test_the_heartbeat_profile_repairs_the_loss_at_once(split):
    """With the default 3 s heartbeat the commands published during the cut block the newer
    ones until the next heartbeat (measured 0.45-2.7 s); the profile's 0.1 s repairs at once."""
    name, _, out, _, rep = split
    if name != "heartbeat_profile":
        pytest.skip("only with the cross-host profile")
    assert json.loads((out / "logs" / "cut.json").read_text())["fastdds_profile"] == str(PROFILE)
    gu = rep["flow"]["gu_side"]
    for topic in ("/gu/steering_cmd", "/gu/main_drum_cmd"):
        assert gu[topic]["resumed_after_up"] < 1.5, (topic, gu[topic])
    # a 2 s cut against the 1 s lockstep deadline: at most three steps go on without commands
    assert rep["sim_node"]["missed_since_cut"] <= 3, rep["sim_node"]


def test_no_namespace_or_process_is_left(split):
    _, proc, out, _, _ = split
    names = _namespaces()
    assert f"kgu{proc.pid}" not in names and f"kctl{proc.pid}" not in names, names
    assert not _leftover_processes(str(out)), _leftover_processes(str(out))


def test_an_interrupted_run_cleans_up(tmp_path):
    out = tmp_path / "interrupted"
    proc = subprocess.Popen(
        ["bash", str(SCRIPT), "--out", str(out), "--cut-at", "100000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        status = out / "logs" / "sim_time"
        end = time.monotonic() + 300
        while time.monotonic() < end and proc.poll() is None:
            if f"kctl{proc.pid}" in _namespaces() and status.exists():
                t = status.read_text().strip()
                if t not in ("", "nan") and float(t) > 1.0:
                    break
            time.sleep(0.2)
        assert proc.poll() is None, proc.communicate()[0][-3000:]
        proc.send_signal(signal.SIGTERM)
        log, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, log[-3000:]
    names = _namespaces()
    assert f"kgu{proc.pid}" not in names and f"kctl{proc.pid}" not in names, names
    assert not _leftover_processes(str(out)), _leftover_processes(str(out))


def test_bad_options_are_refused():
    proc = subprocess.run(
        ["bash", str(SCRIPT), "--cut-side", "both"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert "--cut-side" in proc.stderr


def test_help_is_the_parsers():
    proc = subprocess.run(["bash", str(SCRIPT), "--help"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for opt in ("--out", "--cycles", "--cut-at", "--cut-duration", "--cut-side", "--max-sim-time",
                "--net", "--fastdds-profile", "--capture", "--set"):  # fmt: skip
        assert opt in proc.stdout, opt


def test_the_graph_wait_is_no_weaker_than_the_old_subscriber_counts():
    """Before the sim starts, gu waits (graph.observe) for the links among the recorder and the
    control nodes plus the probes' subscriptions: at least the subscriber counts the script
    waited for before (apps.wait_graph), now with the publishers too."""
    from kite_gu.graph import netns_split, topology

    argv = netns_split.Run(None, netns_split.Net(0), Path("/x"), None).observe_args()
    i = argv.index("kite_gu.graph.observe") + 1
    nodes = [a for a in argv[i:] if not a.startswith("-") and "=" not in a][:4]
    extra = dict(argv[k + 1].rsplit("=", 1) for k, a in enumerate(argv) if a == "--topic")
    want = topology.links(nodes)
    for t, ps in extra.items():
        p, s = (int(x) for x in ps.split("/"))
        p0, s0 = want.get(t, (0, 0))
        want[t] = (p0 + p, s0 + s)
    old = {"/gu/steering_cmd": 2, "/gu/main_drum_cmd": 2, "/estimator/estimate": 2,
           "/estimator/wind": 1, "/controller/state": 1, "/reeling/state": 1,
           "/controller/phase": 5}  # fmt: skip
    for t, n in old.items():
        assert want[t][0] >= 1 and want[t][1] >= n, (t, want.get(t))
