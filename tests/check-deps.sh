#!/usr/bin/env bash
# check-deps: audits the suite's Debian package list against what the build
# and the suite really use, on this machine.
#
#   tests/check-deps.sh [--list FILE] [--build DIR]... [--libs '-lfoo ...'] [--cc CC]
#
# Items audited:
#   headers    every absolute path in the build's .d files (the compiler
#              writes every header it read, system ones included: -MD)
#   libraries  every NEEDED entry (readelf -d) of DIR/shearbench and
#              DIR/tests/test_*, resolved to a file through ldd; and every
#              -l library of the link line, resolved through the compiler
#              (CC -print-file-name=libX.so)
#   programs   what the build and the suite run: the compilers, ar,
#              pkg-config, git (provenance), gnuplot (report plots),
#              chromium (the HTML report's test), timeout, unshare and
#              mount (tests/run.sh), Slurm's commands and daemons and
#              munged (`matrix --slurm`, make check-slurm), clang, clang++,
#              llvm-profdata-14 and llvm-cov-14 (make fuzz-smoke, fuzz-coverage)
# Each item's owning package comes from `dpkg -S` (the path as written, then
# with symlinks resolved, then its merged-/usr twin). An item passes when
# its package is listed in FILE, is pulled in by a listed package
# (Depends and Pre-Depends, recursively, installed ones: `apt-cache depends
# --recurse --installed`), or is an Essential package (on every Debian
# system) or one of theirs. Otherwise the package is named and the exit
# status is 1; an item that no package owns fails too.
set -uo pipefail

list=harness/debian-packages.txt
builds=()
libs=""
cc=${CC:-cc}
cxx=${CXX:-c++}
while [ $# -gt 0 ]; do
  case $1 in
    --list)  list=$2; shift 2 ;;
    --build) builds+=("$2"); shift 2 ;;
    --libs)  libs=$2; shift 2 ;;
    --cc)    cc=$2; shift 2 ;;
    --cxx)   cxx=$2; shift 2 ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "check-deps: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ ${#builds[@]} -gt 0 ] || builds=(build)
for t in dpkg-query apt-cache readelf ldd realpath; do
  command -v "$t" >/dev/null || { echo "check-deps: '$t' is not on PATH: cannot audit" >&2; exit 2; }
done
[ -r "$list" ] || { echo "check-deps: cannot read the package list '$list'" >&2; exit 2; }

tmp=$(mktemp -d) || exit 2
trap 'rm -rf "$tmp"' EXIT

# ---- the packages: listed, installed, and what they pull in ---------------
sed -e 's/#.*//' "$list" | awk 'NF { print $1 }' | sort -u > "$tmp/listed"
[ -s "$tmp/listed" ] || { echo "check-deps: '$list' lists no package" >&2; exit 2; }
status=0
while read -r p; do
  if ! dpkg-query -W -f='${db:Status-Abbrev}' "$p" 2>/dev/null | grep -q '^ii'; then
    echo "check-deps: $p is listed in $list but not installed (run \`make deps\` as root)"
    status=1
  fi
done < "$tmp/listed"
dpkg-query -W -f='${Package} ${Essential}\n' | awk '$2 == "yes" { print $1 }' > "$tmp/essential"
apt-cache depends --recurse --installed --no-recommends --no-suggests --no-conflicts --no-breaks \
    --no-replaces --no-enhances $(cat "$tmp/listed" "$tmp/essential") 2>/dev/null \
  | grep -v '^ ' | tr -d '<>' | sed 's/:.*//' | sort -u > "$tmp/closure"
cat "$tmp/listed" "$tmp/essential" >> "$tmp/closure"
sort -u -o "$tmp/closure" "$tmp/closure"

# ---- the items: "kind<TAB>path<TAB>who uses it" ----------------------------
: > "$tmp/items"
nd=0
for b in "${builds[@]}"; do
  [ -d "$b" ] || { echo "check-deps: no build folder '$b' (run make first)" >&2; exit 2; }
  find "$b" -name '*.d' > "$tmp/dfiles"
  nd=$((nd + $(wc -l < "$tmp/dfiles")))
  # "obj: src hdr hdr \" and -MP's "hdr:" lines: every absolute path, with
  # the object that read it (the .d file's name)
  [ -s "$tmp/dfiles" ] && xargs -d '\n' awk '
    { for (i = 1; i <= NF; i++) { w = $i; sub(/:$/, "", w); if (w ~ /^\//) print "header\t" w "\t" FILENAME } }
  ' < "$tmp/dfiles" | sed -e '/\/tests\/[^/]*\.d$/s/\.d$//' -e 's/\.d$/.o/' >> "$tmp/items"
  for bin in "$b/shearbench" "$b"/tests/test_*; do
    [ -f "$bin" ] && [ -x "$bin" ] || continue
    readelf -d "$bin" 2>/dev/null | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' > "$tmp/needed"
    ldd "$bin" 2>/dev/null > "$tmp/ldd"
    while read -r so; do
      path=$(awk -v so="$so" '$1 == so && $2 == "=>" { print $3 }' "$tmp/ldd" | head -n1)
      if [ -z "$path" ] || [ "$path" = "not" ]; then
        echo "check-deps: $bin needs $so, which the dynamic linker does not find"
        status=1
        continue
      fi
      printf 'library\t%s\t%s\n' "$path" "$bin" >> "$tmp/items"
    done < "$tmp/needed"
  done
done
[ "$nd" -gt 0 ] || { echo "check-deps: no .d files under ${builds[*]} (build first)" >&2; exit 2; }
for l in $libs; do
  case $l in -l*) ;; *) continue ;; esac
  f=$("$cc" -print-file-name="lib${l#-l}.so" 2>/dev/null)
  case $f in
    /*) printf 'library\t%s\t%s\n' "$f" "the link line ($l)" >> "$tmp/items" ;;
    *)  echo "check-deps: the link line's $l: the compiler finds no lib${l#-l}.so"; status=1 ;;
  esac
done
for prog in "$cc" "$cxx" ar pkg-config git gnuplot chromium timeout unshare mount \
            sbatch squeue sacct scancel sinfo slurmctld slurmd munged clang clang++ llvm-profdata-14 llvm-cov-14; do
  path=$(command -v "$prog" 2>/dev/null)
  if [ -z "$path" ]; then
    echo "check-deps: the program '$prog' is not on PATH"
    status=1
    continue
  fi
  printf 'program\t%s\t%s\n' "$path" "$prog" >> "$tmp/items"
done
sort -u -t "$(printf '\t')" -k1,2 -o "$tmp/items" "$tmp/items"

# ---- owners: one dpkg -S over every candidate path -------------------------
# candidates of a path: itself (.. folded), symlinks resolved, and the other
# spelling of merged /usr (/lib <-> /usr/lib, /bin <-> /usr/bin, ...)
cut -f2 "$tmp/items" > "$tmp/ipaths"
xargs -d '\n' realpath -s -m -- < "$tmp/ipaths" > "$tmp/folded"
xargs -d '\n' realpath -m -- < "$tmp/ipaths" > "$tmp/resolved"
paste "$tmp/ipaths" "$tmp/folded" "$tmp/resolved" | awk -F'\t' '
  function twin(x) {
    if (x ~ /^\/usr\/(lib|lib64|bin|sbin)\//) return substr(x, 5)
    if (x ~ /^\/(lib|lib64|bin|sbin)\//) return "/usr" x
    return ""
  }
  { print $1 "\t" $2; print $1 "\t" $3; t = twin($2); if (t != "") print $1 "\t" t
    t = twin($3); if (t != "") print $1 "\t" t }' > "$tmp/cands"
cut -f2 "$tmp/cands" | sort -u > "$tmp/paths"
# "pkg[:arch][, pkg...]: /path"; diversions and misses are left out
xargs -d '\n' dpkg-query -S < "$tmp/paths" 2>/dev/null | grep -v '^diversion' \
  | awk -F': ' '{ path = $NF; sub(/: [^:]*$/, ""); gsub(/:[a-z0-9]+/, ""); gsub(/, /, ","); print path "\t" $0 }' \
  | sort -u > "$tmp/owners"

# ---- the verdict -----------------------------------------------------------
awk -F'\t' -v listf="$list" '
  FILENAME == ARGV[1] { ok[$1] = 1; next }                 # closure
  FILENAME == ARGV[2] { owner[$1] = $2; next }            # owners
  FILENAME == ARGV[3] { if (!($1 in cand)) cand[$1] = $2; else cand[$1] = cand[$1] "\n" $2; next }
  {
    kind = $1; path = $2; who = $3; n++
    ncand = split(cand[path], c, "\n"); pk = ""; if (ncand) path = c[1]
    for (i = 1; i <= ncand && pk == ""; i++) if (c[i] in owner) pk = owner[c[i]]
    what = (kind == "header") ? "a header read by " who : (kind == "library") ? "a library of " who : "the program " who
    if (pk == "") { printf "check-deps: %s (%s) belongs to no Debian package: installed by hand?\n", path, what; bad++; next }
    np = split(pk, ps, ","); good = 0
    for (i = 1; i <= np; i++) if (ps[i] in ok) good = 1
    if (good) { used[pk] = 1; next }
    if (!(pk in missing)) { order[++nm] = pk; missing[pk] = 0 }
    if (missing[pk]++ < 3) example[pk] = example[pk] sprintf("\n    %s (%s)", path, what)
  }
  END {
    for (i = 1; i <= nm; i++) {
      pk = order[i]
      printf "check-deps: %s is neither listed in %s nor pulled in by a package it lists; it provides %d item%s:%s\n",
             pk, listf, missing[pk], (missing[pk] > 1 ? "s" : ""), example[pk]
    }
    k = 0; for (p in used) k++
    if (nm || bad) exit 1
    printf "check-deps: %d headers, libraries and programs, from %d packages, all listed in %s or pulled in by one it lists\n", n, k, listf
  }' "$tmp/closure" "$tmp/owners" "$tmp/cands" "$tmp/items" || status=1
exit $status
