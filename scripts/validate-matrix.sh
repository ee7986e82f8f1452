#!/usr/bin/env bash
# The image route against the truth over resolution × fringes × packing, one
# `photonet validate --ensemble` per case so that each finished case is kept and a rerun
# resumes after the last one (a case is done when its JSON exists).
#   scripts/validate-matrix.sh OUT_DIR [REALIZATIONS]
# Each case writes OUT_DIR/px<P>_q<Q>_n<N>.log (the printed comparison) and .json (every figure).
set -euo pipefail
out=${1:?usage: scripts/validate-matrix.sh OUT_DIR [REALIZATIONS]}
realizations=${2:-4}
photonet=${PHOTONET:-target/release/photonet}
mkdir -p "$out"
for px in 40 20 60; do
  for q in 1.4 1; do
    for n in 0.5 1.5 3; do
      name="px${px}_q${q}_n${n}"
      [ -s "$out/$name.json" ] && continue
      echo "$(date +%T) $name" >&2
      # A case that misses a target exits non-zero; its figures are written all the same.
      "$photonet" validate --ensemble --px-per-d "$px" --size-ratio "$q" --fringes "$n" \
        --realizations "$realizations" --out "$out/$name.json" > "$out/$name.log" 2>&1 || true
      [ -s "$out/$name.json" ] || { echo "$name failed: see $out/$name.log" >&2; exit 1; }
    done
  done
done
