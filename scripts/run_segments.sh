#!/usr/bin/env bash
# run_segments.sh — a long cardem run in segments, each restored from the
# checkpoint of the one before, so that a session that ends loses at most
# one segment; run it again with the same arguments to go on.
#
#   scripts/run_segments.sh PIPELINE.yaml STEM END_MS SEG_MS [cardem run options...]
#
# Writes STEM.ckpt.h5 (the checkpoint: every --checkpoint-every ms, default
# 50, give it among the options to change it; and cardem writes it at the
# end of each segment and when a signal stops one) and STEM_segTTTT.h5, one
# output per segment [T, T + SEG_MS) (T in ms, 4 digits or more), up to
# END_MS. It starts at the checkpoint's time when STEM.ckpt.h5 exists, else
# at 0. The options go to every `cardem run` (e.g. --threads 2,
# --set stimuli.1.t_ms=130; the same ones every time, or the restore may
# refuse the checkpoint). Join the segments with
#   python3 -m cardem.join STEM_seg*.h5 -o STEM.h5
# cardem: $CARDEM, else build/bin/cardem of this source tree.
set -euo pipefail
if [ $# -lt 4 ]; then
    sed -n '2,17p' "$0" >&2
    exit 2
fi
PIPE=$1 STEM=$2 END=$3 SEG=$4
shift 4
SRC=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
CARDEM=${CARDEM:-$SRC/build/bin/cardem}
PY=/usr/bin/python3
die() { echo "run_segments.sh: $*" >&2; exit 2; }
[ -f "$PIPE" ] || die "$PIPE: no such pipeline"
[ -x "$CARDEM" ] || die "$CARDEM: no cardem (build it: bash scripts/build.sh, or set CARDEM)"
[[ "$END" =~ ^[0-9]+$ && "$SEG" =~ ^[0-9]+$ && "$SEG" -gt 0 && "$END" -gt 0 ]] ||
    die "END_MS '$END' and SEG_MS '$SEG' must be whole positive numbers of ms"
EVERY=(--checkpoint-every 50)
for a in "$@"; do [ "$a" = --checkpoint-every ] && EVERY=(); done
CK=$STEM.ckpt.h5
while :; do
    t=0
    if [ -f "$CK" ]; then
        t=$($PY -c "import h5py, sys; print(int(round(float(h5py.File(sys.argv[1], 'r').attrs['t_ms']))))" "$CK") ||
            die "$CK: cannot read its time"
    fi
    [ "$t" -ge "$END" ] && break
    next=$(((t / SEG + 1) * SEG))
    [ "$next" -gt "$END" ] && next=$END
    out=$(printf '%s_seg%04d.h5' "$STEM" "$t")
    R=()
    [ -f "$CK" ] && R=(--restore "$CK")
    echo "run_segments.sh: $(date +%T) segment $t -> $next ms: $out" >&2
    "$CARDEM" run "$PIPE" --quiet "$@" --set "time.duration_ms=$next" "${R[@]}" --checkpoint "$CK" "${EVERY[@]}" \
        --output "$out" || exit $?
done
echo "run_segments.sh: $(date +%T) at $END ms; join: python3 -m cardem.join ${STEM}_seg*.h5 -o $STEM.h5" >&2
