#!/usr/bin/env bash
# make fuzz-coverage: which of the parsers' error messages the seed corpora
# reach. Builds the fuzz targets as plain programs (tests/fuzz/driver.c)
# with clang's source-based coverage, runs each over its corpus, and lists,
# per parser file, every line that raises an error (sw_error_set,
# sw_error_usage, the parsers' fail helpers) that no seed executed.
#   tests/fuzz/coverage.sh LIB BUILDINFO NAME...   (a coverage build of libshearbench.a and its build-info.o)
set -u
lib=$1 info=$2; shift 2
out=build-cov/fuzz
mkdir -p "$out/prof"
rm -f "$out"/prof/*.profraw
CPP=$(make -s --no-print-directory print-fuzz-inc)
LIBS=$(make -s --no-print-directory print-ldlibs)
bins=()
for n in "$@"; do
  clang $CPP -std=c11 -O0 -g -fprofile-instr-generate -fcoverage-mapping -c "tests/fuzz/fuzz_$n.c" \
    -o "$out/fuzz_$n.o" || exit 1
  clang -fprofile-instr-generate -c tests/fuzz/driver.c $CPP -o "$out/driver.o" || exit 1
  clang++ -fprofile-instr-generate "$out/fuzz_$n.o" "$out/driver.o" "$info" "$lib" $LIBS -pthread -o "$out/fuzz_$n" || exit 1
  LLVM_PROFILE_FILE="$out/prof/$n-%p.profraw" "$out/fuzz_$n" > "$out/$n.log" 2>&1 ||
    echo "coverage: fuzz_$n failed on its corpus (see $out/$n.log)"
  bins+=(-object "$out/fuzz_$n")
done
llvm-profdata-14 merge -sparse "$out"/prof/*.profraw -o "$out/all.profdata" || exit 1
# parser file: the functions that read input (error sites elsewhere in the
# file are not the parsers'); "out of memory" sites are not input's doing
parsers=(
  "datasets/sw_load.c:.*"
  "datasets/sw_stack.c:.*"
  "datasets/sw_scene.c:^(bad|parse_.*|set_key|sw_scene_parse)$"
  "harness/sw_matrix.c:^(fail|split|parse_long|parse_int_list|check_dataset|handler|expand|sim_checks|parse|sw_matrix_parse_string|sw_matrix_read_done|reader)$"
  "machines/sim_machine.c:^(sim_parse_size|set_value|validate|sim_machine_parse)$"
  "harness/sw_counters.c:^(formula_check|f_.*|copy_field|sw_event_set_parse)$"
  "harness/sw_calib.c:^(get_num|get_str|sw_calib_from_json)$"
  "harness/sw_tune.c:^(store_section|tune_ini_line|store_read|sw_tune_lookup)$"
  "harness/sw_slurm.c:^(sw_slurm_collect)$"
  "reports/sw_report.c:^(read_val|fill_round|parse_record|load_file)$"
)
total=0 missed=0
for entry in "${parsers[@]}"; do
  f=${entry%%:*} re=${entry#*:}
  [ -f "$f" ] || continue
  llvm-cov-14 show -instr-profile="$out/all.profdata" "${bins[@]:1}" "$f" -name-regex="$re" 2>/dev/null \
    | sed -n 's/^ *\([0-9]*\)| *\([0-9.kKMG]*\)|\(.*\)$/\1\t\2\t\3/p' | sort -n -u > "$out/lines.tsv"
  while IFS=$'\t' read -r line cnt src; do
    case "$src" in *"out of memory"*) continue ;; esac
    case "$src" in *sw_error_set\(*|*sw_error_usage\(*|*return\ fail\(*|*fail\(c,*|*return\ bad\(*) ;; *) continue ;; esac
    [ -n "$cnt" ] || continue
    total=$((total + 1))
    if [ "$cnt" = 0 ]; then
      missed=$((missed + 1))
      printf '%s:%s: not reached: %s\n' "$f" "$line" "$(sed 's/^ *//' <<<"$src" | cut -c1-110)"
    fi
  done < "$out/lines.tsv"
done
echo "fuzz-coverage: $((total - missed)) of $total error sites in the parsers reached by the seed corpora"
