#!/usr/bin/env python3
"""Replays a dataset CSV through the fusion and prints `t,heading_deg` per
sample set, or with --summary one JSON object with samples, rmse_deg and
max_abs_err_deg (errors against heading_ref, which the log must have).

    replay_log.py LOG [--method raw|kalman|correlation] [--window N]
                      [--declination DEG] [--summary]
"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import skewmag  # noqa: E402
from skewmag.log import LogError, read_log  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log")
    ap.add_argument("--method", default="correlation", choices=["raw", "kalman", "correlation"])
    ap.add_argument("--window", type=int, default=skewmag.WINDOW_PAPER_LONG)
    ap.add_argument("--declination", type=float, default=0.0)
    ap.add_argument("--summary", action="store_true")
    args = ap.parse_args(argv)
    try:
        log = read_log(args.log)
    except (OSError, LogError) as e:
        print("replay_log: %s" % e, file=sys.stderr)
        return 2
    try:
        # The paper's mounting for three sensors, the tetrahedron otherwise.
        fusion = skewmag.Fusion(sensor_count=log.sensor_count, method=args.method,
                                window=args.window, declination_deg=args.declination)
        outs = fusion.update_batch(log.t, log.fields, accel=log.accel)
    except skewmag.SkewmagError as e:
        print("replay_log: %s" % e, file=sys.stderr)
        return 1
    if not args.summary:
        for o in outs:
            print("%.6f,%.6f" % (o.t, o.heading_deg))
        return 0
    if log.heading_ref is None:
        print("replay_log: --summary needs a heading_ref column", file=sys.stderr)
        return 2
    errs = [(o.magnetic_heading_deg - ref + 540.0) % 360.0 - 180.0 for o, ref in zip(outs, log.heading_ref)]
    print(json.dumps({
        "samples": len(errs),
        "rmse_deg": math.sqrt(sum(e * e for e in errs) / len(errs)),
        "max_abs_err_deg": max(abs(e) for e in errs),
        "method": args.method,
        "window": args.window,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
