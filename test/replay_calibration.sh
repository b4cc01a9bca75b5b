#!/bin/sh
# skewmag calibrate + skewmag replay --calibration end to end: a simulated hand
# tumble of uncalibrated sensors, calibrated by the library, replays with a
# heading RMSE close to the true calibration's and far below the uncalibrated.
# usage: replay_calibration.sh SKEWMAG_CLI WORKDIR
set -eu
cli=$1
dir=$2
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir"
"$cli" calibrate --simulate cal.csv --truth true.cal --seed 3 >/dev/null
"$cli" calibrate cal.csv --out ours.cal --align reference >/dev/null
rmse() { "$cli" replay cal.csv --method correlation "$@" --summary | sed 's/.*"rmse_deg":\([0-9.]*\).*/\1/'; }
none=$(rmse)
ours=$(rmse --calibration ours.cal)
true_=$(rmse --calibration true.cal)
echo "heading RMSE: uncalibrated $none, ours $ours, true calibration $true_ (deg)"
awk -v n="$none" -v o="$ours" -v t="$true_" 'BEGIN { exit !(n > 10 && o < t + 0.5 && o < 2) }'
echo "not a calibration" > bad.cal
if "$cli" replay cal.csv --method correlation --calibration bad.cal --summary 2> err.txt; then
  echo "a malformed calibration file was accepted"; exit 1
fi
grep -q "line 1" err.txt
