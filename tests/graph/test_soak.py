"""kite_gu.graph.soak: what it hands full_cycle (the run itself stubbed: no graph flown)."""

from __future__ import annotations

from kite_gu.apps import soak_report
from kite_gu.graph import full_cycle, soak


def test_the_full_cycle_options_after_the_dashes_reach_the_run(tmp_path, monkeypatch):
    runs = []

    def run(sc, out, opts, **kw):
        runs.append((sc, opts))
        return full_cycle.Result(out, 0, 0, 1.0, {})

    monkeypatch.setattr(full_cycle, "run", run)
    monkeypatch.setattr(soak_report, "main", lambda argv: 0)
    argv = ["--cycles", "2", "--out", str(tmp_path / "s"), "--"]
    extra = ["--compression", "zstd", "--compose", "--viz", "--namespace", "/gu2"]
    assert soak.main([*argv, *extra, "--max-sim-time", "40"]) == 0
    ((sc, opts),) = runs
    assert sc.params.control.supervisor.cycles == 2
    assert (opts.compression, opts.compose, opts.max_sim_time) == ("zstd", True, 40.0)
    assert opts.viz and opts.namespace == "/gu2" and opts.record
    assert opts == full_cycle.Options.from_args(
        full_cycle.parser().parse_args([*extra, "--max-sim-time", "40"])
    )


def test_a_soak_without_recording_is_refused(tmp_path, monkeypatch, capsys):
    def run(*a, **kw):
        raise AssertionError("flown")

    monkeypatch.setattr(full_cycle, "run", run)
    assert soak.main(["--out", str(tmp_path / "s"), "--", "--no-record"]) == 2
    assert "--no-record: the soak checks the bag" in capsys.readouterr().err
