"""kite_gu.graph.rundir: a new output directory per run, an existing --out refused."""

from __future__ import annotations

import time

import pytest

from kite_gu.core.errors import ConfigError
from kite_gu.graph import full_cycle, rundir

T = time.mktime((2026, 12, 17, 18, 30, 5, 0, 0, -1))


def test_runs_without_out_never_collide(tmp_path):
    a = rundir.output_dir(None, tmp_path / "runs", "bag", now=T)
    b = rundir.output_dir(None, tmp_path / "runs", "bag", now=T)  # the same second
    c = rundir.output_dir(None, tmp_path / "runs", "bag", now=T + 1)
    assert [p.name for p in (a, b, c)] == [
        "2026_12_17-18_30_05",
        "2026_12_17-18_30_05_2",
        "2026_12_17-18_30_06",
    ]
    assert all(p.is_dir() for p in (a, b, c))


def test_a_given_out_is_taken_unless_it_holds_the_jobs_output(tmp_path):
    assert rundir.output_dir(tmp_path / "x", tmp_path, "bag") == tmp_path / "x"
    (tmp_path / "x" / "bag").mkdir(parents=True)
    with pytest.raises(ConfigError, match="bag exists; choose another --out"):
        rundir.output_dir(tmp_path / "x", tmp_path, "bag")
    assert rundir.output_dir(tmp_path / "x", tmp_path, "replayed") == tmp_path / "x"


def test_the_main_job_twice_without_out_gets_two_directories(tmp_path):
    ap = full_cycle.parser()
    base = str(tmp_path / "full_cycle")
    outs = [full_cycle.resolve(ap.parse_args(["--default-out", base]))[1] for _ in range(2)]
    assert outs[0] != outs[1] and all(o.parent == tmp_path / "full_cycle" for o in outs)
    (tmp_path / "mine" / "bag").mkdir(parents=True)
    with pytest.raises(ConfigError, match="--out: .*mine/bag exists"):
        full_cycle.resolve(ap.parse_args(["--out", str(tmp_path / "mine")]))
