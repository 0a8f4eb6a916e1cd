#!/bin/sh
# Same-run side-by-side of explicit DEM iterations per second, porestudy vs YADE 2023.02a
# (issue 13 Deliver 5; BENCHMARKS.md "Explicit DEM, same-run side-by-side with YADE 2023.02a").
# From the repository root:  sh benches/yade/side_by_side.sh [STATES_DIR]
# Needs `yade` (Debian: apt-get install yade). Runs: write the bench states; our bench (1 and 2
# threads); YADE -j1 and -j2 at 1k, 10k, 40k; our bench again (brackets load changes).
set -e
D=${1:-/tmp/yade-bench-states}
echo "## commit $(git rev-parse --short HEAD)$(git diff --quiet || echo ' + local changes')"
nproc; lscpu | head -15; yade --version 2>/dev/null | grep -i version || true
cargo bench --no-default-features --bench dem -- write-states "$D"
echo "## ours"; uptime; nice -n 5 cargo bench --no-default-features --bench dem 2>/dev/null
for T in 1 2; do
  for N in 1000 10000 40000; do
    echo "## yade -j$T N=$N"; uptime
    nice -n 5 yade -j$T -n -x benches/yade/explicit_iterations.py "$D" $N 2>&1 | grep '^|'
  done
done
echo "## ours again"; uptime; nice -n 5 cargo bench --no-default-features --bench dem 2>/dev/null
uptime
