/* The machines table of a report (see sw_report_hosts.h). */
#include "sw_report_hosts.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *sw_rhosts_name(const json_t *host)
{
    const char *h = json_string_value(json_object_get(host, "hostname"));
    return h && *h ? h : "unknown host";
}

/* "32 KiB" for a byte count. */
static void fmt_kib(char *out, size_t n, json_int_t bytes)
{
    if (bytes >= (json_int_t)1 << 20 && bytes % ((json_int_t)1 << 20) == 0)
        snprintf(out, n, "%lld MiB", (long long)(bytes >> 20));
    else
        snprintf(out, n, "%lld KiB", (long long)(bytes >> 10));
}

/* The size of the data/unified cache `name` ("L1d", "L2", "L3") and how many
 * logical CPUs share one, or "-" when hwloc saw none. */
static void cache_cell(const json_t *host, const char *name, char *out, size_t n)
{
    size_t i;
    json_t *c;
    json_array_foreach(json_object_get(host, "caches"), i, c) {
        const char *nm = json_string_value(json_object_get(c, "name"));
        if (nm && !strcmp(nm, name)) {
            char sz[32];
            fmt_kib(sz, sizeof sz, json_integer_value(json_object_get(c, "size")));
            json_int_t sh = json_integer_value(json_object_get(c, "shared_pus"));
            snprintf(out, n, "%s%s", sz, sh > 1 ? " (shared)" : "");
            return;
        }
    }
    snprintf(out, n, "-");
}

int sw_rhosts_table(const json_t *hosts, sw_rx_table *t, char *note, size_t nn)
{
    const int cols = 10;
    if (sw_rx_table_init(t, (int)json_object_size(hosts) + 1, cols, 0x3u | (1u << 8) | (1u << 9)) != 0)
        return -1;
    const char *head[] = { "host", "CPU", "CPUs / cores", "L1d", "L2", "L3", "latency L1d / L2 / L3 / DRAM ns",
                           "copy GB/s (1 / all threads)", "build", "kernel" };
    for (int c = 0; c < cols; c++)
        sw_rx_table_set(t, 0, c, "%s", head[c]);
    int row = 1, unprobed = 0;
    const char *name;
    json_t *h;
    json_object_foreach((json_t *)hosts, name, h) {
        char buf[160];
        sw_rx_table_set(t, row, 0, "%s", name);
        sw_rx_table_set(t, row, 1, "%s", json_string_value(json_object_get(h, "cpu_model")) ?: "?");
        sw_rx_table_set(t, row, 2, "%lld / %lld", (long long)json_integer_value(json_object_get(h, "logical_cpus")),
                        (long long)json_integer_value(json_object_get(h, "physical_cores")));
        const char *lv[3] = { "L1d", "L2", "L3" };
        for (int k = 0; k < 3; k++) {
            cache_cell(h, lv[k], buf, sizeof buf);
            sw_rx_table_set(t, row, 3 + k, "%s", buf);
        }
        json_t *pr = json_object_get(h, "probe");
        if (json_is_object(pr)) {
            json_t *lat = json_object_get(pr, "latency_ns");
            const char *lv4[4] = { "L1d", "L2", "L3", "DRAM" };
            size_t l = 0;
            buf[0] = '\0';
            for (int k = 0; k < 4; k++) {
                json_t *v = json_object_get(lat, lv4[k]);
                l += (size_t)snprintf(buf + l, l < sizeof buf ? sizeof buf - l : 0, "%s", k ? " / " : "");
                if (json_is_number(v))
                    l += (size_t)snprintf(buf + l, l < sizeof buf ? sizeof buf - l : 0, "%.1f", json_number_value(v));
                else
                    l += (size_t)snprintf(buf + l, l < sizeof buf ? sizeof buf - l : 0, "-");
            }
            sw_rx_table_set(t, row, 6, "%s", buf);
            json_t *bw = json_object_get(pr, "copy_gbps");
            double one = json_number_value(json_object_get(bw, "1")), all = 0;
            int most = 0;
            const char *k;
            json_t *v;
            json_object_foreach(bw, k, v) {
                int th = atoi(k);
                if (th > most) {
                    most = th;
                    all = json_number_value(v);
                }
            }
            if (most > 0)
                sw_rx_table_set(t, row, 7, "%.1f / %.1f (%d)", one, all, most);
            else
                sw_rx_table_set(t, row, 7, "-");
        } else {
            unprobed++;
            sw_rx_table_set(t, row, 6, "no probe");
            sw_rx_table_set(t, row, 7, "no probe");
        }
        json_t *b = json_object_get(h, "build");
        const char *commit = json_string_value(json_object_get(b, "commit"));
        if (!commit)
            commit = json_string_value(json_object_get(h, "commit"));
        sw_rx_table_set(t, row, 8, "%.12s %s", commit ? commit : "?", json_string_value(json_object_get(h, "compiler")) ?: "");
        sw_rx_table_set(t, row, 9, "%s", json_string_value(json_object_get(h, "kernel")) ?: "?");
        row++;
    }
    snprintf(note, nn, "Caches as hwloc reports them (one instance; shared: by several logical CPUs). Latency "
                       "(median ns per dependent load) and copy bandwidth are the host's `shearbench probe` as "
                       "its records carry it (measured)%s.",
             unprobed ? "; \"no probe\": that host's records were taken before `shearbench probe` ran there "
                        "(run it there, then re-run the matrix)" : "");
    return 0;
}
