#!/bin/sh
# Instruction counts (callgrind Ir) of VolPack's and shearbench's serial
# frames over the same views: `compare volpack` under callgrind, collecting
# only inside vp_render (VolPack's frame: model matrix, shade table,
# vpRenderClassifiedVolume) and sw_render_begin_frame + sw_render_frame_serial
# (shearbench's: set-up, compositing, warp). Repeatable on a loaded host,
# unlike wall time. valgrind has no AVX-512: the binary is built for an AVX2
# machine (ARCH, default -march=znver1, the host the earlier counts were made
# on) in its own folder (IR_BUILD, default build-ir).
#
#   harness/ir-compare.sh DATASET...     (env: FRAMES=4 STEP=45 JOBS=1)
#
# IR_BIN=PATH counts that binary instead (a copy kept from an earlier build:
# IR_KEEP=1 leaves the temporary folder with its shearbench-ir).
#
# Prints one line a dataset: frames, VolPack Ir a frame, shearbench Ir a
# frame (and of it the compositing), the ratio shearbench / VolPack.
set -eu
IR_BUILD=${IR_BUILD:-build-ir}
ARCH=${ARCH:--march=znver1}
FRAMES=${FRAMES:-4}
STEP=${STEP:-45}
JOBS=${JOBS:-1}
[ $# -ge 1 ] || { echo "usage: $0 DATASET..." >&2; exit 2; }
command -v valgrind >/dev/null || { echo "$0: valgrind not found" >&2; exit 1; }
d=$(mktemp -d)
[ -n "${IR_KEEP:-}" ] && echo "kept in $d" >&2 || trap 'rm -rf "$d"' EXIT
bin=${IR_BIN:-}
if [ -z "$bin" ]; then
make --no-print-directory -s BUILD="$IR_BUILD" ARCH="$ARCH" "$IR_BUILD/libshearbench.a" \
    "$IR_BUILD/build-info.o" "$IR_BUILD/harness/commands/main.o" >&2
# the command without OpenImageIO (tests/ir/nooiio.c says why)
libs=$(make --no-print-directory -s print-ldlibs | tr ' ' '\n' | grep -v '^-lOpenImageIO' | tr '\n' ' ')
cc -std=c11 -O2 -Ikernels/base -Ikernels -Idatasets -Iharness -c tests/ir/nooiio.c -o "$d/nooiio.o"
# shellcheck disable=SC2086
cc -pthread "$IR_BUILD/harness/commands/main.o" "$d/nooiio.o" "$IR_BUILD/build-info.o" \
    "$IR_BUILD/libshearbench.a" $libs -o "$d/shearbench-ir"
bin=$d/shearbench-ir
fi
one() {
    valgrind --tool=callgrind --callgrind-out-file="$d/$1.out" --collect-atstart=no \
        --toggle-collect=vp_render --toggle-collect=sw_render_begin_frame \
        --toggle-collect=sw_render_frame_serial \
        "$bin" compare volpack --dataset "$1" --frames "$FRAMES" --step "$STEP" \
        --explain-below 0 >"$d/$1.log" 2>&1 || { echo "$0: $1: callgrind run failed:" >&2; tail -5 "$d/$1.log" >&2; return 1; }
    callgrind_annotate --inclusive=yes --threshold=100 "$d/$1.out" >"$d/$1.ann" 2>/dev/null
    # inlined code makes callgrind_annotate print a function more than once
    # (by source file and by object); its inclusive cost is the largest
    awk -v ds="$1" -v n="$((FRAMES + 1))" '
        function ir(s) { gsub(",", "", s); return s + 0 }
        function f(name, x) { if (x > c[name]) c[name] = x }
        /:vp_render( \[|$)/ { f("vp", ir($1)) }
        /:sw_render_begin_frame( \[|$)/ { f("bf", ir($1)) }
        /:sw_render_frame_serial( \[|$)/ { f("fs", ir($1)) }
        /:composite_g_[a-z_]*( \[|$)/ { f("cp", ir($1)) }
        END {
            vp = c["vp"]; sb = c["bf"] + c["fs"]
            if (!vp || !c["fs"]) { printf "%s: functions not found in the profile\n", ds > "/dev/stderr"; exit 1 }
            printf "%-16s frames %d  VolPack %8.2f M  shearbench %8.2f M (composite %7.2f M)  ratio %.3f\n",
                   ds, n, vp / n / 1e6, sb / n / 1e6, c["cp"] / n / 1e6, sb / vp
        }' "$d/$1.ann"
}
fail=0
if [ "$JOBS" -gt 1 ]; then
    for ds in "$@"; do (one "$ds" >"$d/$ds.line") & done
    wait || fail=1
    for ds in "$@"; do cat "$d/$ds.line"; done
else
    for ds in "$@"; do one "$ds" || fail=1; done
fi
exit $fail
