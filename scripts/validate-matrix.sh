#!/usr/bin/env bash
# The image route against the truth over resolution × fringes × packing, one
# `photonet validate --ensemble` per case so that each finished case is kept and a rerun
# resumes after the last one (a case is done when its JSON exists).
#   [JOBS=N] scripts/validate-matrix.sh OUT_DIR [REALIZATIONS]
# Each case writes OUT_DIR/px<P>_q<Q>_n<N>.log (the printed comparison, with a line of progress
# per packing) and .json (every figure). JOBS cases run at once, each on one thread. Each packing
# read back is kept below OUT_DIR/packings/ (its frames are committed, its pictures not), so an
# interrupted case resumes from its last complete packing.
set -euo pipefail
out=${1:?usage: [JOBS=N] scripts/validate-matrix.sh OUT_DIR [REALIZATIONS]}
export realizations=${2:-4}
export photonet=${PHOTONET:-target/release/photonet}
export out
jobs=${JOBS:-1}
mkdir -p "$out"
todo=()
for px in 40 20 60; do
  for q in 1.4 1; do
    for n in 0.5 1.5 3; do
      name="px${px}_q${q}_n${n}"
      [ -s "$out/$name.json" ] || todo+=("$px $q $n")
    done
  done
done
[ ${#todo[@]} -eq 0 ] && { echo "every case is done" >&2; exit 0; }
run_case() {
  local px=$1 q=$2 n=$3
  local name="px${px}_q${q}_n${n}"
  echo "$(date +%T) $name" >&2
  # A case that misses a target exits non-zero; its figures are written all the same.
  RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-$([ "$JOBS" -gt 1 ] && echo 1 || nproc)} \
    "$photonet" validate --ensemble --px-per-d "$px" --size-ratio "$q" --fringes "$n" \
    --realizations "$realizations" --keep "$out/packings" --out "$out/$name.json" \
    > "$out/$name.log" 2>&1 || true
  [ -s "$out/$name.json" ] || { echo "$name failed: see $out/$name.log" >&2; return 1; }
}
export -f run_case
export JOBS=$jobs
printf '%s\n' "${todo[@]}" | xargs -P "$jobs" -L 1 bash -c 'run_case "$@"' _
