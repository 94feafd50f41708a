/*
 * The shearbench subcommands. Each takes the arguments after its name
 * (argv[0] is the subcommand name) and returns the exit status:
 * 0 success, 1 failure, 2 bad usage. Only these functions print errors.
 */
#ifndef SW_COMMANDS_H
#define SW_COMMANDS_H

#include "sw_util.h"

typedef struct sw_command {
    const char *name;
    const char *summary;
    int (*run)(int argc, char **argv);
} sw_command;

/* Prints "shearbench NAME: message" for err and returns 2 for usage errors,
 * 1 otherwise. */
int sw_cmd_fail(const char *cmd, const sw_error *err);

int sw_cmd_render(int argc, char **argv);
int sw_cmd_run(int argc, char **argv);
int sw_cmd_compare(int argc, char **argv);
int sw_cmd_datasets(int argc, char **argv);
int sw_cmd_probe(int argc, char **argv);
int sw_cmd_sim(int argc, char **argv);
int sw_cmd_matrix(int argc, char **argv);
int sw_cmd_report(int argc, char **argv);
int sw_cmd_tune(int argc, char **argv);
int sw_cmd_accuracy(int argc, char **argv);
int sw_cmd_calibrate(int argc, char **argv);

#endif
