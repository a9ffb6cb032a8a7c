#!/usr/bin/env bash
# Peak RSS of `hydrobond sweep … --out file` (summary streamed to the file chunk by chunk) on
# the (K, Kf) study of benches/sweep.rs, at 10^2, 10^4 and 10^5 points: streaming keeps it flat
# (issue 9). Peak RSS is GNU time's "Maximum resident set size".
#
# Run from the workspace root after `cargo build --release`:
#   benches/sweep_rss.sh            # 2 threads (the default: one per core)
#   THREADS=1 benches/sweep_rss.sh
set -euo pipefail
bin=${HYDROBOND:-target/release/hydrobond}
threads=${THREADS:-2}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%-8s %-12s %-10s %-12s %s\n' points "peak RSS" wall "summary" command
for kn in 1 100 1000; do
    n=$((kn * 100))
    args=(sweep examples/valve_cylinder_load.hbm --t-end "0.5 s"
        --vary "K=5e-6..2e-5 m^2/s/Pa^0.5:$kn" --vary "Kf=0.5..3 kN*s/m:100"
        --threads "$threads" --quiet --out "$out/summary-$n.csv")
    /usr/bin/time -v -o "$out/time-$n" "$bin" "${args[@]}" 2>"$out/stderr-$n"
    rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$out/time-$n")
    wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$out/time-$n")
    size=$(du -h "$out/summary-$n.csv" | cut -f1)
    printf '%-8s %-12s %-10s %-12s %s\n' "$n" "$rss kB" "$wall" "$size" "$bin ${args[*]}"
    grep -q "$n of $n points run" "$out/stderr-$n" || { cat "$out/stderr-$n"; exit 1; }
done
