"""Robust-stability certificate (eqn:QuadStabCrit) of the retraction loops a parameter file flies.

    python -m kite_gu.apps.certify [--params FILE] [--speeds {schedule,box}]
        [--box KEY=VALUE ...] [--scan] [--json FILE]

Builds :func:`kite_gu.core.certificate.certify` for the gains in ``control.retraction`` of
``FILE`` (default: the defaults) over the operating box (:class:`kite_gu.core.robust.OperatingBox`,
changed with ``--box``, e.g. ``--box requested_speed_min=2.0`` or ``--box wind_speeds=[5,6,8]``)
and prints per controller the gains flown, the box, the measured bounds, whether it is
certified and the margin. ``--speeds`` picks the reel-in speeds of each grid point: ``schedule``
(default) those the supervisor's reel-in schedule flies for the requested speeds
``requested_speed_min``-``reel_in_speed_max`` (1.5-3.5 m/s), ``box`` the first certificate's
range from ``reel_in_speed_min`` (0) up to the schedule's ceiling (for comparison). ``--scan``
adds the certified ranges of ``kappa`` and ``K_c`` over a small grid; ``--json`` writes the
whole result.

Exit code 0 when both certificates hold, 1 otherwise, 2 on a bad parameter file or box setting.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

from kite_gu.core import certificate as ce
from kite_gu.core.errors import ConfigError
from kite_gu.core.params import load_params, replace_path
from kite_gu.core.robust import OperatingBox

#: grids of --scan
KAPPA1_GRID = (0.1, 0.2, 0.3, 0.5, 0.8, 1.2, 2.0, 3.0, 5.0)
KAPPA2_GRID = (0.5, 1.0, 1.5, 2.5, 4.0, 6.0, 10.0)
K_C_GRID = (0.05, 0.1, 0.15, 0.2, 0.28, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0)


def _scan_text(params, box: OperatingBox) -> str:
    ki = params.control.retraction.integral_gain
    rows = ce.scan_scheduled_gains(
        params, KAPPA1_GRID, KAPPA2_GRID, box, kappa_i=ki if ki > 0.0 else None
    )
    cell = {(r["kappa1"], r["kappa2"]): r for r in rows}
    lines = [
        "Scheduled elevation gains over the box (Y certified, . every vertex Hurwitz but no "
        "common P, x a vertex unstable)" + (f", kappa_i = {ki:g}" if ki > 0.0 else ""),
        "  kappa_1 \\ kappa_2 " + " ".join(f"{k:>5g}" for k in KAPPA2_GRID),
    ]
    for k1 in KAPPA1_GRID:
        marks = []
        for k2 in KAPPA2_GRID:
            r = cell[(float(k1), float(k2))]
            marks.append("Y" if r["feasible"] else ("." if r["max_spectral_abscissa"] < 0 else "x"))
        lines.append(f"  {k1:>16g} " + " ".join(f"{m:>5}" for m in marks))
    vrows = ce.scan_velocity_angle_gain(params, K_C_GRID, box)
    ok = [r["feasible"] for r in vrows]
    runs = ce.certified_intervals(K_C_GRID, ok)
    lines += [
        "",
        f"Velocity-angle K_c over the box (K_theta = {params.control.retraction.k_theta:g}):",
        "  " + " ".join(f"{r['k_c']:g}:{'Y' if r['feasible'] else '-'}" for r in vrows),
        "  certified on the grid: "
        + (", ".join(f"{a:g}..{b:g} m/rad" for a, b in runs) if runs else "none"),
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="certify", description=__doc__.split("\n")[0])
    ap.add_argument("--params", help="SystemParams YAML file (default: the defaults)")
    ap.add_argument(
        "--box", action="append", default=[], metavar="KEY=VALUE", help="OperatingBox setting"
    )
    ap.add_argument(
        "--speeds",
        choices=("schedule", "box"),
        help="reel-in speeds of the box: those the schedule flies (default) or the first "
        "certificate's 0 up to the schedule's ceiling (OperatingBox.speeds)",
    )
    ap.add_argument("--scan", action="store_true", help="also scan kappa and K_c")
    ap.add_argument("--json", metavar="FILE", help="write the whole result as JSON")
    args = ap.parse_args(argv)
    try:
        params = load_params(args.params)
        box = OperatingBox()
        if args.speeds is not None:
            box = replace_path(box, "speeds", args.speeds)
        for item in args.box:
            key, sep, text = item.partition("=")
            if not sep or not key:
                raise ConfigError(f"--box {item!r}: expected KEY=VALUE")
            box = replace_path(box, key, yaml.safe_load(text))
        cert = ce.certify(params, box)
    except (ConfigError, ValueError) as exc:
        print(f"certify: error: {exc}", file=sys.stderr)
        return 2
    print(ce.format_report(cert))
    if args.scan:
        print()
        print(_scan_text(params, box))
    if args.json:
        Path(args.json).write_text(json.dumps(cert, indent=1) + "\n")
    return 0 if cert["certified"] else 1


if __name__ == "__main__":
    sys.exit(main())
