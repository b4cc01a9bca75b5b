#!/bin/sh
# skewmag simulate --calibration-out + skewmag replay --calibration: the
# detector's columns on a replayed log. With the chips' exact calibration the
# rows flag the magnet's pass (the log's disturbance_ref above 2 uT) and not
# the clean stretches (below 1 uT), and the gyro evidence (ev_gyro, the last
# column) is written once its reference is learnt; uncalibrated sensors are
# flagged throughout (docs/detection.md says why).
# usage: replay_detection.sh SKEWMAG_CLI WORKDIR
set -eu
cli=$1
dir=$2
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir"
"$cli" simulate magnet-pass --seed 2 --duration 40 --out log.csv --calibration-out exact.cal > /dev/null
grep -q '^\[sensor 2\]' exact.cal
"$cli" replay log.csv --method correlation --calibration exact.cal --out rows.csv
"$cli" replay log.csv --method correlation --out raw.csv
# One replay row per log row; the log's disturbance_ref beside the row's
# disturbed flag and ev_gyro, found by their header names.
check() {
  grep -v '^#' log.csv > log.data
  paste -d, log.data "$1" | awk -F, -v want="$2" '
    NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "disturbance_ref") r = i; if ($i == "disturbed") f = i;
                                           if ($i == "ev_gyro") g = i }
              if (!r || !f || !g) { print "columns missing"; exit 1 } next }
    { n++; if ($g != "") ng++
      if ($r > 2.0) { nd++; td += $f } else if ($r < 1.0) { nc++; fc += $f } }
    END { tp = td / nd; fp = fc / nc; gy = ng / n
          printf "%s: %d rows, TP %.3f (%d), FP %.3f (%d), ev_gyro on %.3f\n", want, n, tp, nd, fp, nc, gy
          if (n < 3900 || nd < 200 || nc < 1000) exit 1
          if (want == "calibrated" && (tp < 0.95 || fp > 0.02 || gy < 0.5)) exit 1
          if (want == "uncalibrated" && fp < 0.9) exit 1 }'
}
check rows.csv calibrated
check raw.csv uncalibrated
# An unwritable calibration path is an error, said on stderr, and no log is written.
"$cli" simulate turntable-clean --duration 1 --out x.csv --calibration-out no/such/dir/x.cal 2> err.txt && exit 1
grep -q 'no/such/dir/x.cal' err.txt
[ ! -e x.csv ]
