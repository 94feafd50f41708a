# The records that reports/paper/ keeps (harness/paper.sh): what the
# findings table reads, without the per-size arrays, the per-frame miss
# counts and the host description (jq -c -f harness/paper-slim.jq).
def phase: with_entries(select(.key | test("^(refs|misses|cold|capacity|conflict|true_sharing|false_sharing|upgrades|local|remote_2hop|remote_3hop|contention_cycles|page_faults|diffs|messages|busy_s|stall_s|sync_s|barrier_s|lock_s|flag_s|data_s|diff_s|memory_s)$")));
{ schema, kind, status, reason, matrix, cell, config, tuning,
  result: (.result | if . then { frame_ms, frame_ms_all, profiled_frames, partitioned_frames, image_checksum } else null end),
  threads: (.threads | if . then map({ tid, rows, steals, steal_rows, idle_s,
            phases: (.phases | map_values({ total_s, wait_s })) }) else null end),
  host: { build: .host.build | { id, commit, dirty } },
  sim: (.sim | if . then {
    machine, procs, cache_size, line, assoc, override, coherence, clock_mhz, frame_s, first_frames,
    steady_frame_ms, time_s, steady_time_s,
    total: (.total | phase), first: (.first | phase), steady: (.steady | phase),
    phases: (.phases | map_values(phase)),
    frames: (.frames | map({ frame_s, time_s })),
    sweep: (.sweep | map({ cache_size, assoc, line, miss_rate, steady: { miss_rate: .steady.miss_rate, frames: .steady.frames } })),
    working_set } else null end) }
| with_entries(select(.value != null))
