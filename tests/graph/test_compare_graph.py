"""scripts/compare_settings.sh through the graph: SIGTERM in the middle of a flight stops
that flight's nodes (none is left running) and keeps the flights done."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path


def _ours(marker: str) -> list[int]:
    """PIDs of the processes whose command line names ``marker`` (this test's directory)."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if marker in cmd and int(d.name) != os.getpid():
            pids.append(int(d.name))
    return pids


def test_sigterm_stops_the_flight_in_the_air(tmp_path, ros_env):
    sched = tmp_path / "s.yaml"
    sched.write_text("schedule:\n  wind_speed: [5.0]\n  reel_out_factor: [1.6]\n")
    out = tmp_path / "cmp"
    cmd = [sys.executable, "-m", "kite_gu.apps.compare_settings", "--schedule", str(sched)]
    cmd += ["--settings", "paper", "--winds", "5", "--seeds", "9", "--cycles", "1"]
    cmd += ["--out", str(out)]
    proc = subprocess.Popen(cmd, env=ros_env, stderr=subprocess.PIPE, text=True)
    try:
        sim = str(out / "paper_w5_s9")
        end = time.monotonic() + 120
        # the flight's sim_node is up (its command line names the flight's parameter file)
        while not [p for p in _ours(sim) if p != proc.pid] and time.monotonic() < end:
            assert proc.poll() is None, proc.stderr.read()
            time.sleep(0.2)
        nodes = [p for p in _ours(sim) if p != proc.pid]
        assert nodes, "the flight's nodes never started"
        time.sleep(2.0)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + signal.SIGTERM, err[-3000:]
    assert "interrupted (SIGTERM)" in err
    left = _ours(str(tmp_path))
    assert not left, f"still running after the comparison ended: {left}"
    assert not (out / "rows.jsonl").exists()  # the flight cut short is not a row
