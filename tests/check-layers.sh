#!/usr/bin/env bash
# tests/check-layers.sh [--root DIR] LAYER... — `make check-layers`: every
# #include "X" of the C and C++ sources in the layer folders (LAYER, lowest
# first, as LAYERS in the Makefile) names a header of the includer's own
# layer or of a layer before it. So the graph of the folders stays a DAG:
# an edge only ever points down the list.
#
# A quoted include resolves as the compiler resolves it: a path relative to
# the including file first, then the layer folders. It fails (exit 1, one
# line each, FILE:LINE: reason) on
#   - an include of a header in a later layer ("includes 'sw_matrix.h' of
#     harness, a layer above kernels");
#   - a header name held by two layer folders (which one a file gets would
#     depend on the order of -I);
#   - an include that names no file of the tree (a system header belongs in
#     <...>);
#   - a C or C++ source in a folder below a layer that is no layer itself
#     (a new folder must take its place in LAYERS).
# Header-only includes, generated files (BUILD/build-info.c) and tests/ are
# not checked: tests sit above every layer.
set -u
root=.
if [ "${1:-}" = --root ]; then root=$2; shift 2; fi
[ $# -gt 0 ] || { echo "usage: tests/check-layers.sh [--root DIR] LAYER... (lowest first)" >&2; exit 2; }
cd "$root" || exit 2
layers=("$@")
declare -A rank=() owner=() dup=()
for i in "${!layers[@]}"; do
  l=${layers[$i]}
  [ -d "$l" ] || { echo "check-layers: layer folder '$l' does not exist" >&2; exit 2; }
  rank[$l]=$i
done
order=$(IFS='<'; echo "${layers[*]}" | sed 's/</ < /g')

# which layer holds each header name (files directly in the layer folder)
for l in "${layers[@]}"; do
  for h in "$l"/*.h; do
    [ -e "$h" ] || continue
    b=${h##*/}
    if [ -n "${owner[$b]:-}" ]; then dup[$b]="${owner[$b]} and $l"; else owner[$b]=$l; fi
  done
done

bad=0 files=0 edges=0
say() { echo "$1"; bad=$((bad + 1)); }
for b in "${!dup[@]}"; do say "check-layers: header name '$b' is in two layers: ${dup[$b]}"; done

# sources in folders that are no layer
top=$(for l in "${layers[@]}"; do echo "${l%%/*}"; done | sort -u)
while IFS= read -r f; do
  d=${f%/*}
  [ -n "${rank[$d]:-}" ] || say "$f: in folder '$d', which is no layer (add it to LAYERS in the Makefile: $order)"
done < <(find $top \( -name '*.c' -o -name '*.cc' -o -name '*.h' \) -print | sort)

for l in "${layers[@]}"; do
  r=${rank[$l]}
  for f in "$l"/*.c "$l"/*.cc "$l"/*.h; do
    [ -e "$f" ] || continue
    files=$((files + 1))
    while IFS=: read -r line inc; do
      if [[ $inc == */* ]]; then
        p=$(realpath -m --relative-to=. "$l/$inc")
        d=${p%/*}
        if [ ! -e "$p" ]; then say "$f:$line: includes '$inc': no such file in the tree"; continue; fi
        to=${rank[$d]:-}
        [ -n "$to" ] || { say "$f:$line: includes '$inc': '$d' is no layer"; continue; }
        tl=$d
      elif [ -e "$l/$inc" ]; then
        continue
      else
        tl=${owner[$inc]:-}
        [ -n "$tl" ] || { say "$f:$line: includes '$inc': no header of that name in the layers ($order); a system header is included with <...>"; continue; }
        to=${rank[$tl]}
      fi
      edges=$((edges + 1))
      [ "$to" -le "$r" ] || say "$f:$line: includes '$inc' of $tl, a layer above $l (the order: $order)"
    done < <(awk '/^[ \t]*#[ \t]*include[ \t]*"/ { s = $0; sub(/^[^"]*"/, "", s); sub(/".*/, "", s); print NR ":" s }' "$f")
  done
done
if [ $bad -gt 0 ]; then
  echo "check-layers: $bad fault(s) against the layer order ($order)"
  exit 1
fi
echo "check-layers: $files files, $edges includes across folders, every one down the order $order"
