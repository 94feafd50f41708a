#include <stdio.h>

#include "sw_commands.h"

int sw_cmd_fail(const char *cmd, const sw_error *err)
{
    fprintf(stderr, "shearbench %s: %s\n", cmd, err && err->msg[0] ? err->msg : "failed");
    return err && err->usage ? 2 : 1;
}
