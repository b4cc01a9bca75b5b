#!/bin/sh
# skewmag replay --lat/--lon/--date: the World Magnetic Model configures the
# fusion. The true heading must be the magnetic one plus the model's
# declination there; incomplete or conflicting options are refused (exit 2).
# Exit 77 (skipped) when no coefficient file is embedded or found.
# usage: replay_geomag.sh SKEWMAG_CLI WORKDIR
set -eu
cli=$1
dir=$2
rm -rf "$dir" && mkdir -p "$dir" && cd "$dir"
where="--lat -33.9 --lon 18.4 --date 2027-03-01"  # Cape Town: D ≈ -26°
if ! "$cli" geomag $where --json > field.json 2> geomag.err; then
  cat geomag.err; echo "no World Magnetic Model here: skipped"; exit 77
fi
decl=$(sed 's/.*"declination_deg":\([-0-9.]*\).*/\1/' field.json)
"$cli" simulate turntable-clean --seed 2 --duration 5 --out log.csv > /dev/null
"$cli" replay log.csv --method correlation $where --out rows.csv
# heading_deg - magnetic_heading_deg, wrapped, on every row, equals D.
awk -F, -v d="$decl" '
  /^#/ || /^t,/ { next }
  { e = $2 - $3 - d; while (e > 180) e -= 360; while (e < -180) e += 360
    if (e > 1e-3 || e < -1e-3) { print "row " NR ": true - magnetic = " $2 - $3 ", D = " d; bad = 1; exit }
    n++ }
  END { if (bad || n < 400) exit 1; print n " rows: true heading = magnetic + D (" d " deg)" }' rows.csv
# The model's point configures exactly what the explicit options would: the
# same rows as --declination D --reference-field F --inclination I with the
# values skewmag geomag printed (to its 6 decimals). The log is Munich's field
# (48.6 uT) and Cape Town's is about 25 uT, so the detector's norm evidence
# (ev_norm) must be far above its 1 uT tolerance: the reference got there.
total=$(sed 's/.*"total_nt":\([-0-9.]*\).*/\1/' field.json)
incl=$(sed 's/.*"inclination_deg":\([-0-9.]*\).*/\1/' field.json)
field=$(awk -v t="$total" 'BEGIN { printf "%.9f", t / 1000 }')
"$cli" replay log.csv --method correlation --declination "$decl" --reference-field "$field" \
  --inclination "$incl" --out explicit.csv
awk -F, 'FNR == NR { if (!/^#/) row[FNR] = $0; next }
  /^#/ { next }
  /^t,/ { for (i = 1; i <= NF; i++) if ($i == "ev_norm") c = i; next }
  { split(row[FNR], e, ",")
    for (i = 2; i <= NF; i++) { d = $i - e[i]; if (d > 2e-3 || d < -2e-3) { print "row " FNR " column " i ": " $i " vs " e[i]; exit 1 } }
    if (FNR > 100) { n++; s += $c } }
  END { if (!n) exit 1; printf "rows equal the explicit options; mean ev_norm %.1f\n", s / n; exit !(s / n > 10) }' \
  explicit.csv rows.csv
refused() {
  rc=0
  "$cli" replay log.csv --method correlation --summary "$@" > /dev/null 2> err.txt || rc=$?
  [ "$rc" -eq 2 ] || { echo "exit $rc, not 2, for: $*"; cat err.txt; exit 1; }
}
refused --lat 10 --lon 10
refused --lat 10 --lon 10 --date 2027-01-01 --declination 2
refused --lat 10 --lon 10 --date 2027-01-01 --reference-field 50 --inclination 60
refused --lat 91 --lon 10 --date 2027-01-01
refused --lat 10 --lon 10 --date 2027-01-01 --height 2000
refused --lat 10 --lon 10 --date 2027-02-30
if "$cli" replay log.csv --method correlation --summary --lat 10 --lon 10 --date 2031-01-01 2> err.txt; then
  echo "a date outside the model was accepted"; exit 1
fi
grep -q "validity" err.txt
echo "replay --lat/--lon/--date OK"
