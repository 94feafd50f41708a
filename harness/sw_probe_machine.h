/*
 * sw_probe_machine — the `host` machine for the simulator, written from a
 * probe as an ordinary machine description file (the format of machines/NAME.machine)
 * under <config dir>/machines/host.machine, where `shearbench sim --machine
 * host` finds it.
 */
#ifndef SW_PROBE_MACHINE_H
#define SW_PROBE_MACHINE_H

#include <stddef.h>

#include "sw_probe.h"

/* Formats the description into buf (n bytes); returns its length, or -1
 * with err when the probe has no usable cache levels or latencies. */
int sw_probe_machine_text(const sw_host_probe *p, char *buf, size_t n, sw_error *err);
/* Writes it atomically to <config>/machines/host.machine; path_out gets the path. */
int sw_probe_machine_save(const sw_host_probe *p, char *path_out, size_t n, sw_error *err);

#endif
