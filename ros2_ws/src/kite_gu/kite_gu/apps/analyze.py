"""Analyse recorded runs: per-cycle metrics, figures, a report and a CSV export per bag, and a
side-by-side comparison of two or more bags (docs/analysis.md).

    analyze BAG [--out DIR] [--params FILE] [--no-figures] [--no-csv]
    analyze BAG_A BAG_B --compare [--out DIR]

(``ros2 run kite_gu analyze ...`` on a ROS 2 install.) One bag: writes ``metrics.json``,
``series.csv``, ``ground_wind.csv``, the PNG figures and ``report.md`` into DIR (default: beside
the bag, ``RUN/analysis`` for a bag ``RUN/bag`` as ``scripts/full_cycle.sh`` leaves it, else
``BAG_analysis``) and prints the per-cycle table. Several bags: each is analysed into its own
directory; with ``--compare`` into ``DIR/<run name>/`` with ``DIR/compare.md`` beside them.

Exit codes: 0 every product made for every bag; 1 something could not be made (a topic
missing, a truncated bag analysed from its complete chunks, no power cycle in the data) but
what could be was; 2 a path is not a bag or cannot be read, or the command line is wrong.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from kite_gu import bag as kbag
from kite_gu.core.errors import ConfigError
from kite_gu.core.metrics import format_table

EXIT_OK, EXIT_PARTIAL, EXIT_UNREADABLE = 0, 1, 2


def default_out(bag: Path) -> Path:
    """``RUN/analysis`` for ``RUN/bag``; else ``<bag>_analysis`` beside the bag."""
    bag = Path(bag).resolve() if Path(bag).exists() else Path(bag)
    if bag.name == "bag" and bag.is_dir():
        return bag.parent / "analysis"
    stem = bag.stem if bag.is_file() else bag.name
    return bag.parent / f"{stem}_analysis"


def _err(msg: str) -> None:
    print(f"analyze: error: {msg}", file=sys.stderr)


def _warn(msg: str) -> None:
    print(f"analyze: warning: {msg}", file=sys.stderr)


def load(bag: str, params: str | None, namespace: str | None = None):
    """The :class:`~kite_gu.analysis.series.Run` of ``bag`` (of the ground unit under
    ``namespace``, default the bag's one), or ``None`` after printing why it cannot be read."""
    from kite_gu.analysis.series import load_run

    try:
        return load_run(bag, params, namespace=namespace)
    except (kbag.BagError, ConfigError, OSError) as exc:
        _err(str(exc))
        return None


def report_run(run, out: Path, figures: bool, csv: bool, quiet: bool) -> int:
    """Write the outputs of one run, print its table and warnings; returns its exit code."""
    from kite_gu.analysis import report

    t0 = time.perf_counter()
    files = report.analyse_to(out, run, figures=figures, csv=csv)
    code = EXIT_OK
    if run.truncated:
        _warn(f"{run.path}: truncated bag, analysed what it holds: {run.truncated}")
        code = EXIT_PARTIAL
    for product, why in run.unavailable.items():
        _warn(f"{run.path}: no {product}: {why}")
        code = EXIT_PARTIAL
    for note in run.notes:
        if not note.startswith("truncated bag"):
            print(f"analyze: note: {note}", file=sys.stderr)
    if not quiet:
        print(f"{run.name} ({run.path}):")
        print(format_table(run.cycles) if run.cycles else "  no power cycle")
        print(
            f"read {run.read_time_s:.1f} s, wrote {len(files)} files in "
            f"{time.perf_counter() - t0:.1f} s into {out} (report: {out / 'report.md'})"
        )
    return code


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="analyze",
        description="Per-cycle metrics, figures, report and CSV export of recorded runs "
        "(exit 0: complete, 1: partly analysed, 2: unreadable input).",
    )
    ap.add_argument("bags", nargs="+", metavar="BAG", help="bag directory or .mcap file")
    ap.add_argument("--out", type=Path, help="output directory (see the module docstring)")
    ap.add_argument(
        "--compare",
        action="store_true",
        help="compare the bags side by side (2 to 4 bags): DIR/compare.md",
    )
    ap.add_argument(
        "--params",
        action="append",
        default=[],
        metavar="FILE",
        help="the run's parameters (default: params.yaml beside the bag); once per bag",
    )
    ap.add_argument(
        "--namespace",
        metavar="NS",
        help="the ground unit to read, for a bag of several (default: the bag's one unit, "
        "in whatever namespace it flew)",
    )
    ap.add_argument("--no-figures", action="store_true", help="no PNG figures")
    ap.add_argument("--no-csv", action="store_true", help="no CSV export")
    ap.add_argument("--quiet", action="store_true", help="print only warnings and errors")
    args = ap.parse_args(argv)
    if args.namespace is not None:
        from kite_gu.ros import interface as itf

        try:
            args.namespace = itf.check_namespace(args.namespace)
        except ValueError as exc:
            ap.error(str(exc))
    if args.params and len(args.params) != len(args.bags):
        ap.error(f"--params given {len(args.params)} times for {len(args.bags)} bags")
    if args.compare and not 2 <= len(args.bags) <= 4:
        ap.error(f"--compare needs 2 to 4 bags, got {len(args.bags)}")
    t0 = time.perf_counter()
    params = args.params or [None] * len(args.bags)
    runs = [load(b, p, args.namespace) for b, p in zip(args.bags, params, strict=True)]
    codes = [EXIT_UNREADABLE] if any(r is None for r in runs) else []
    ok = [r for r in runs if r is not None]
    if not ok or (args.compare and codes):
        return EXIT_UNREADABLE
    names = _unique_names([r.name for r in ok])
    base = args.out
    if args.compare and base is None:
        base = default_out(ok[0].path).parent / ("compare_" + "_".join(names))
    dirs = []
    for run, name in zip(ok, names, strict=True):
        if base is not None and (args.compare or len(args.bags) > 1):
            out = base / name
        else:
            out = base if base is not None else default_out(run.path)
        dirs.append(out)
        codes.append(report_run(run, out, not args.no_figures, not args.no_csv, args.quiet))
    if args.compare:
        from kite_gu.analysis import report

        path = report.write_compare(base, ok, [report.relative(d, base) for d in dirs])
        if not args.quiet:
            print(f"comparison: {path}")
    if not args.quiet:
        print(f"total {time.perf_counter() - t0:.1f} s")
    return max(codes)


def _unique_names(names: list[str]) -> list[str]:
    out, seen = [], {}
    for n in names:
        k = seen.get(n, 0)
        seen[n] = k + 1
        out.append(n if k == 0 else f"{n}_{k + 1}")
    if len(set(out)) != len(out):  # a name_2 that existed already
        out = [f"{i + 1}_{n}" for i, n in enumerate(names)]
    return out


if __name__ == "__main__":
    sys.exit(main())
