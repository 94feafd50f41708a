/*
 * sw_counters_none — the backend without counters: --counters none, or
 * `auto` on a machine where nothing opens. Every value reads unavailable,
 * with the reason the setup found for that event (or `disabled`), so a
 * caller can run the same code path with and without a PMU.
 */
#include "sw_counters.h"

#include <string.h>

static int none_prepare(sw_counters *ctx, sw_error *err)
{
    (void)ctx;
    (void)err;
    return 0;
}

static int none_open(const sw_counters *ctx, sw_counter_group *g, sw_error *err)
{
    (void)err;
    sw_counter_group_init(g, ctx);
    for (int i = 0; i < g->n; i++) {
        const sw_counter_event *e = &ctx->set.events[i];
        g->why[i] = e->why != SW_UNAVAIL_NONE ? e->why : SW_UNAVAIL_DISABLED;
        g->err_no[i] = e->err_no;
    }
    return 0;
}

static int none_toggle(sw_counter_group *g, sw_error *err)
{
    (void)g;
    (void)err;
    return 0;
}

static int none_read(sw_counter_group *g, sw_counter_sample *out, sw_error *err)
{
    (void)err;
    memset(out, 0, sizeof *out);
    out->n = g->n;
    for (int i = 0; i < g->n && i < SW_COUNTERS_MAX; i++)
        out->why[i] = (uint8_t)g->why[i];
    return 0;
}

static void none_close(sw_counter_group *g)
{
    (void)g;
}

const sw_counters_backend sw_counters_backend_none = {
    .name = "none",
    .prepare = none_prepare,
    .open = none_open,
    .enable = none_toggle,
    .disable = none_toggle,
    .read = none_read,
    .close = none_close,
};
