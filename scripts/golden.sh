#!/usr/bin/env bash
# golden.sh — record the outputs of a build, and compare two recordings byte for byte.
#
#   scripts/golden.sh record OUT [PART]   build this checkout (release, PORESTUDY_REVISION=golden
#                                         so that the revision fields do not differ) and write
#                                         every golden output under OUT
#   scripts/golden.sh compare A B         compare two recordings: every file byte for byte, except
#                                         the per-run stage timings (the `timings` table), the
#                                         commands' stderr (wall times) and, in their stdout, the
#                                         recording folder and the numbers of timing lines
#
# PART (default all): quick (CLI outputs: oedometer in every solver mode except active-set,
# forces, drain, bridge, consolidate, quickstart), slow (active-set oedometers), studies
# (model-test, bishop --max-seeds 2, pendular --max-seeds 1, culligan-refd --max-seeds 5).
#
# Used by the refactoring of issue "one definition per fact": the science must not move. A
# difference is a bug or a stated, tested correction.
#
# Environment: GOLDEN_TARGET (cargo target folder for the golden build; default
# target/golden, so that the build with the fixed revision does not invalidate the usual one),
# JOBS (threads for the study runs; default 2).
set -euo pipefail
cd "$(dirname "$0")/.."

cmd=${1:-}
case "$cmd" in
record)
  out=${2:?usage: golden.sh record OUT [PART]}
  part=${3:-all}
  target=${GOLDEN_TARGET:-$PWD/target/golden}
  PORESTUDY_REVISION=golden CARGO_TARGET_DIR="$target" cargo build --release --bin porestudy >&2
  bin="$target/release/porestudy"
  mkdir -p "$out/cli" "$out/log"
  out=$(cd "$out" && pwd)
  fx=$PWD/tests/fixtures
  jobs=${JOBS:-2}
  run() { # name, then the command line; stdout to cli/<name>.out, stderr to log/<name>.err
    local name=$1
    shift
    echo "golden: $name" >&2
    "$bin" "$@" >"$out/cli/$name.out" 2>"$out/log/$name.err" || {
      echo "golden: $name failed (rc $?), see $out/log/$name.err" >&2
      return 1
    }
  }
  c=$out/cli
  if [[ $part == all || $part == quick || $part == slow ]]; then
    # DEM states of YADE 2023.02a: the loose fixture state and the dense (0° compaction) rerun.
    run import-loose dem import --packing "$fx/yade-mech/oed_N1000_s1_trap_packing.txt" \
      --contacts "$fx/yade-mech/oed_N1000_s1_trap_contacts.csv" -o "$c/loose.state"
    run import-dense dem import --packing "$fx/yade-mech-rerun/oed_N1000_s1_c0_packing.txt" \
      --contacts "$fx/yade-mech-rerun/oed_N1000_s1_c0_contacts.csv" -o "$c/dense.state"
  fi
  if [[ $part == all || $part == quick ]]; then
    for st in loose dense; do
      for solver in auto quasi-static explicit; do
        for trap in with without; do
          run "oed-$st-$solver-$trap" oedometer "$c/$st.state" --solver "$solver" \
            --trapping "$trap" --gamma 10 --script-schedule \
            -o "$c/oed-$st-$solver-$trap.csv" --layers "$c/oed-$st-$solver-$trap-layers.csv"
        done
      done
      run "modulus-$st" dem modulus "$c/$st.state"
    done
    for pc in 5 10 25; do
      run "forces-$pc" forces "$fx/yade/packing_N1000.txt" --pc-norm "$pc" -o "$c/forces-$pc.csv"
    done
    run drain-1000 drain "$fx/yade/packing_N1000.txt" -o "$c/drain-1000.csv"
    run drain-4000 drain "$fx/yade/packing_N4000.txt" -o "$c/drain-4000.csv"
    run bridge-pc bridge --r1 1e-3 --r2 0.8e-3 --gap 2e-5 --pc 1000 --theta 10 --csv
    run bridge-vol bridge --r1 1e-3 --r2 1e-3 --gap 0 --volume 1e-11 --csv
    run consolidate-408 packing consolidate -n 408 --box-mm 5,6,5 --refd --seed 1 \
      --threads 1 -o "$c/consolidate-408.dem"
    run quickstart run --out "$out/data" --jobs "$jobs" --progress quiet
  fi
  if [[ $part == all || $part == slow ]]; then
    for st in loose dense; do
      run "oed-$st-active-set-with" oedometer "$c/$st.state" --solver active-set \
        --trapping with --gamma 10 --script-schedule \
        -o "$c/oed-$st-active-set-with.csv" --layers "$c/oed-$st-active-set-with-layers.csv"
    done
  fi
  if [[ $part == all || $part == studies ]]; then
    run model-test run studies/model-test.toml --out "$out/data" --jobs "$jobs" --progress quiet
    run bishop run studies/bishop.toml --max-seeds 2 --out "$out/data" --jobs "$jobs" --progress quiet
    run pendular run studies/pendular.toml --max-seeds 1 --out "$out/data" --jobs "$jobs" --progress quiet
    run culligan-refd run studies/culligan-refd.toml --max-seeds 5 --out "$out/data" --jobs "$jobs" --progress quiet
  fi
  echo "golden: recorded in $out" >&2
  ;;
compare)
  a=${2:?usage: golden.sh compare A B}
  b=${3:?usage: golden.sh compare A B}
  a=$(cd "$a" && pwd)
  b=$(cd "$b" && pwd)
  # Stage timings are wall times (not science); the logs hold wall times too. The commands'
  # standard output is compared after naming the recording folder DIR and masking the
  # numbers of its timing lines (wall times, ms per iteration, factor/solve seconds).
  status=0
  diff -rq -x timings -x log -x '*.out' "$a" "$b" || status=1
  norm() { # recording root, file
    sed -E -e "s|$1|DIR|g" \
      -e 's/(wall_time_s +)[0-9.]+/\1T/' \
      -e 's/(_ms_per_iter,|_s,)[0-9.e-]+/\1T/' \
      -e 's/ in [0-9.]+ s / in T s /' "$2"
  }
  for f in "$a"/cli/*.out; do
    g="$b/cli/$(basename "$f")"
    if [[ ! -e $g ]]; then
      echo "only in $a: cli/$(basename "$f")"
      status=1
    elif ! diff <(norm "$a" "$f") <(norm "$b" "$g") >/dev/null; then
      echo "stdout differs: cli/$(basename "$f")"
      status=1
    fi
  done
  if [[ $status == 0 ]]; then
    echo "golden: identical ($(find "$a" -type f -not -path '*/timings/*' -not -path '*/log/*' | wc -l) files)"
  else
    echo "golden: DIFFERENT" >&2
    exit 1
  fi
  ;;
*)
  sed -n '2,19p' "$0"
  exit 2
  ;;
esac
