/* cli.h - the kiri command line's subcommands, one cli_<name>.c each.
 * Each takes argv after the subcommand name and returns the exit code:
 * 0 success, 1 bad input, 2 usage. Only the front end prints. */
#ifndef KIRI_CLI_H
#define KIRI_CLI_H

#include "base/error.h"

#include <stdio.h>

enum { CLI_OK = 0, CLI_BAD_INPUT = 1, CLI_USAGE = 2 };

int cli_gen(int argc, char **argv);
int cli_info(int argc, char **argv);
int cli_cut(int argc, char **argv);
int cli_bench(int argc, char **argv);
int cli_solve(int argc, char **argv);

/* A whole argument as a finite number: 0, or -1 (nothing stored). */
int cli_parse_double(const char *s, double *out);

/* "kiri CMD: msg [arg]" and the command's usage line on stderr; returns
 * CLI_USAGE. */
int cli_usage_error(const char *cmd, void (*usage_line)(FILE *), const char *msg, const char *arg);

/* Print "kiri: <formatted error>" to stderr. */
void cli_print_error(const kiri_error *err);

#endif
