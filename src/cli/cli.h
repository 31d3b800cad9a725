/* cli.h - the kiri command line's subcommands, one cli_<name>.c each, and
 * what they share (cli_args.c): reading argv, numbers, usage errors.
 * Each command takes argv from its own name on (argv[0] is "solve", ...) and
 * returns the exit code: 0 success, 1 bad input, 2 usage. Only the front end
 * prints. */
#ifndef KIRI_CLI_H
#define KIRI_CLI_H

#include "base/error.h"

#include <getopt.h>
#include <stdio.h>

enum { CLI_OK = 0, CLI_BAD_INPUT = 1, CLI_USAGE = 2 };

int cli_gen(int argc, char **argv);
int cli_info(int argc, char **argv);
int cli_cut(int argc, char **argv);
int cli_bench(int argc, char **argv);
int cli_solve(int argc, char **argv);
/* kiri solve SCENE.yaml (cli_scene.c); cli_solve hands a scene over. */
int cli_solve_scene(int argc, char **argv);
/* kiri watch SCENE.yaml (cli_watch.c): re-solve as the scene's files are saved. */
int cli_watch(int argc, char **argv);

/* A command's argv read with getopt_long, in the order typed (options and
 * operands interleaved, nothing reordered, so the first mistake is the one
 * reported) and strictly: an option counts only when spelled in full as one
 * argument, "-o" or "--output", never abbreviated ("--out"), glued ("-ofile")
 * or clustered ("-hv"). Abbreviations would change meaning the day an option
 * with the same prefix is added; scripts keep working as written. */
typedef struct cli_args {
    int argc;
    char **argv;                   /* argv[0] is the command's name */
    const struct option *longopts; /* each option's val is unique */
    unsigned flags;                /* CLI_ARGS_* */
    int rest;                      /* after "--": every argument is an operand */
    char optstring[32];            /* getopt's: "-:" and the short options */
    /* Filled by cli_args_next: */
    const char *typed;             /* the argument as typed, for messages */
    const char *value;             /* the option's value (NULL: missing), or the operand */
} cli_args;

enum {
    CLI_ARGS_LONG_EQUALS = 1,  /* also "--name=VALUE" */
    CLI_ARGS_SHORT_EQUALS = 2, /* also "-c=VALUE" */
    CLI_ARGS_NUMBERS = 4,      /* "-3" is an operand (a negative number), not an option */
    CLI_ARGS_DASHDASH = 8      /* "--" ends the options; without it "--" is unknown */
};

/* cli_args_next's results besides an option's val. */
enum { CLI_ARG_END = -1, CLI_ARG_OPERAND = 1, CLI_ARG_UNKNOWN = '?' };

/* Start reading argv; shortopts as getopt's ("ho:"), at most 29 characters. */
void cli_args_begin(cli_args *a, int argc, char **argv, const char *shortopts,
                    const struct option *longopts, unsigned flags);

/* The next argument: an option's val (value NULL when its value is missing),
 * CLI_ARG_OPERAND (value is the operand), CLI_ARG_UNKNOWN (typed is the
 * unknown or misspelled option), or CLI_ARG_END. */
int cli_args_next(cli_args *a);

/* For options that take several values (--pull DX DY DZ): the k-th argument
 * after the option's value (0-based), NULL past the end; cli_args_skip
 * consumes n of them. */
const char *cli_args_extra(const cli_args *a, int k);
void cli_args_skip(cli_args *a, int n);

/* A whole argument as a finite number: 0, or -1 (nothing stored). */
int cli_parse_double(const char *s, double *out);

/* "kiri CMD: msg [arg]" and the command's usage line on stderr; returns
 * CLI_USAGE. */
int cli_usage_error(const char *cmd, void (*usage_line)(FILE *), const char *msg, const char *arg);

/* Print "kiri: <formatted error>" to stderr. */
void cli_print_error(const kiri_error *err);

#endif
