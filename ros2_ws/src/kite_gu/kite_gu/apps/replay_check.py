"""Compare the estimator and controller outputs of a replay with those of the original run.

    python -m kite_gu.apps.replay_check ORIGINAL_BAG REPLAYED_BAG [--tol 1e-9]

Both bags are matched by header stamp on ``/gu/steering_cmd`` (``delta_ref``) and
``/estimator/estimate`` (the kinematic states, velocity angles and the validity flag). Prints
how many stamps matched, the largest difference of each quantity, and the first stamps that
differ. Exit 0 when every stamp of the original is in the replay and every value agrees within
``--tol``; 1 otherwise; 2 on a bag it cannot read.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from kite_gu import bag as kbag
from kite_gu.ros import interface as itf

ESTIMATE_FIELDS = ("azimuth", "elevation", "length", "gamma", "gamma_r", "valid")


def read_outputs(path: str | Path) -> dict[str, dict[int, tuple[float, ...]]]:
    """``{"steering": {stamp_ns: (delta_ref,)}, "estimate": {stamp_ns: (...)}}``; an estimate
    of an earlier layout (other joint names, e.g. the reference bag's before ``rejected`` was
    added) is read by name."""
    layouts: dict[tuple[str, ...], list[int] | None] = {}
    out: dict[str, dict[int, tuple[float, ...]]] = {"steering": {}, "estimate": {}}
    with kbag.open_bag(path) as reader:
        conns = [c for c in reader.connections if c.topic in (itf.STEERING_CMD, itf.ESTIMATE)]
        topics = {c.topic for c in conns}
        for t in (itf.STEERING_CMD, itf.ESTIMATE):
            if t not in topics:
                raise KeyError(f"{path}: the bag has no {t}")
        for conn, _, raw in reader.messages(connections=conns):
            msg = kbag.decode(reader, conn.msgtype, raw)
            ns = itf.stamp_ns(msg.header.stamp)
            if conn.topic == itf.STEERING_CMD:
                if tuple(msg.name) == itf.STEERING_NAMES and msg.position:
                    out["steering"][ns] = (msg.position[0],)
            else:
                names = tuple(msg.name)
                if names not in layouts:
                    ok = names[:3] == itf.ESTIMATE_NAMES[:3] and set(ESTIMATE_FIELDS) <= set(names)
                    layouts[names] = [names.index(n) for n in ESTIMATE_FIELDS] if ok else None
                idx = layouts[names]
                if idx is not None and len(msg.position) == len(names):
                    p, v = msg.position, msg.velocity
                    out["estimate"][ns] = tuple(p[i] for i in idx) + tuple(v[:3])
    return out


def _diff(a: float, b: float) -> float:
    if a != a and b != b:
        return 0.0
    if a != a or b != b:
        return math.inf
    return abs(a - b)


def compare(orig: dict, replay: dict, tol: float) -> tuple[bool, list[str]]:
    lines: list[str] = []
    ok = True
    for key, names in (
        ("steering", ("delta_ref",)),
        ("estimate", ESTIMATE_FIELDS + ("phi_dot", "theta_dot", "r_dot")),
    ):
        a, b = orig[key], replay[key]
        common = sorted(set(a) & set(b))
        missing = sorted(set(a) - set(b))
        worst = [0.0] * len(names)
        bad_stamps = []
        for s in common:
            d = [_diff(x, y) for x, y in zip(a[s], b[s], strict=True)]
            for i, v in enumerate(d):
                worst[i] = max(worst[i], v)
            if max(d) > tol:
                bad_stamps.append(s)
        lines.append(
            f"{key}: {len(common)} of {len(a)} stamps in both, {len(missing)} missing in the "
            f"replay, {len(bad_stamps)} differ by more than {tol:g}"
        )
        lines.append(
            "  largest difference: "
            + ", ".join(f"{n} {w:.3g}" for n, w in zip(names, worst, strict=True))
        )
        if bad_stamps:
            lines.append(
                "  first differing stamps [s]: "
                + ", ".join(f"{s * 1e-9:.2f}" for s in bad_stamps[:5])
            )
        if missing:
            lines.append(
                "  first missing stamps [s]: " + ", ".join(f"{s * 1e-9:.2f}" for s in missing[:5])
            )
        ok = ok and not bad_stamps and not missing and bool(common)
    return ok, lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="replay_check", description=__doc__.split("\n")[0])
    ap.add_argument("original")
    ap.add_argument("replayed")
    ap.add_argument("--tol", type=float, default=1e-9)
    args = ap.parse_args(argv)
    try:
        orig = read_outputs(args.original)
        rep = read_outputs(args.replayed)
    except (kbag.BagError, KeyError, OSError, ValueError) as exc:
        print(f"replay_check: error: {exc}", file=sys.stderr)
        return 2
    ok, lines = compare(orig, rep, args.tol)
    print("\n".join(lines))
    print("replay_check: outputs match" if ok else "replay_check: outputs DIFFER")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
