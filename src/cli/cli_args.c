/* cli_args.c - what every kiri command shares: its argv read with getopt_long
 * (strictly, in the order typed), whole-argument numbers, and its messages. */
#include "cli/cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void cli_args_begin(cli_args *a, int argc, char **argv, const char *shortopts,
                    const struct option *longopts, unsigned flags)
{
    memset(a, 0, sizeof *a);
    a->argc = argc;
    a->argv = argv;
    a->longopts = longopts;
    a->flags = flags;
    /* "-": operands come back in place (ordering RETURN_IN_ORDER), never
     * moved behind the options; ":": a missing value is reported, not
     * printed. getopt prints nothing else either (opterr 0). */
    snprintf(a->optstring, sizeof a->optstring, "-:%s", shortopts);
    opterr = 0;
    /* optind 0 restarts getopt's scan; one call on an empty argv makes it
     * take up this optstring's ordering now, so that cli_args_next may step
     * over a negative number itself before getopt has seen anything. */
    static char empty[] = "", *none[] = {empty, NULL};
    optind = 0;
    getopt_long(1, none, a->optstring, longopts, NULL);
    optind = 1;
}

static int takes_value(const cli_args *a, int c)
{
    const char *s = c > 0 && c < 256 && c != ':' ? strchr(a->optstring + 2, c) : NULL;
    if (s)
        return s[1] == ':';
    for (const struct option *o = a->longopts; o && o->name; o++)
        if (o->val == c)
            return o->has_arg != no_argument;
    return 0;
}

/* Is typed option c written in full: "-c" or "--name", or, where the flags
 * allow, "-c=VALUE" or "--name=VALUE"? */
static int spelled_in_full(const cli_args *a, int c, const char *typed)
{
    int eq_short = (a->flags & CLI_ARGS_SHORT_EQUALS) && takes_value(a, c);
    int eq_long = (a->flags & CLI_ARGS_LONG_EQUALS) && takes_value(a, c);
    if (c > 0 && c < 256 && c != ':' && strchr(a->optstring + 2, c) && typed[0] == '-' &&
        typed[1] == c && (typed[2] == '\0' || (eq_short && typed[2] == '=')))
        return 1;
    for (const struct option *o = a->longopts; o && o->name; o++) {
        size_t n = strlen(o->name);
        if (o->val == c && !strncmp(typed, "--", 2) && !strncmp(typed + 2, o->name, n) &&
            (typed[2 + n] == '\0' || (eq_long && typed[2 + n] == '=')))
            return 1;
    }
    return 0;
}

/* "-3", "-0.5": a negative number, when the command takes those. */
static int looks_negative(const char *s)
{
    return s[0] == '-' && s[1] >= '0' && s[1] <= '9';
}

int cli_args_next(cli_args *a)
{
    a->typed = a->value = NULL;
    int at = optind;
    if (at < a->argc && (a->rest || ((a->flags & CLI_ARGS_NUMBERS) && looks_negative(a->argv[at])))) {
        optind = at + 1;
        a->typed = a->value = a->argv[at];
        return CLI_ARG_OPERAND;
    }
    if (a->rest)
        return CLI_ARG_END;
    int c = getopt_long(a->argc, a->argv, a->optstring, a->longopts, NULL);
    if (c == -1) {
        if (at >= a->argc)
            return CLI_ARG_END;
        /* getopt stops only at the end or at "--". */
        a->typed = a->argv[at];
        if (!(a->flags & CLI_ARGS_DASHDASH))
            return CLI_ARG_UNKNOWN;
        a->rest = 1;
        return cli_args_next(a);
    }
    a->typed = a->argv[at];
    if (c == 1) {
        a->value = optarg;
        return CLI_ARG_OPERAND;
    }
    if (c == '?')
        return CLI_ARG_UNKNOWN;
    if (c == ':') /* the value is missing: report the option itself */
        c = optopt;
    else
        a->value = optarg;
    if (!spelled_in_full(a, c, a->typed)) {
        a->value = NULL;
        return CLI_ARG_UNKNOWN;
    }
    /* getopt reads "-o=FILE" as -o with the value "=FILE". */
    if (a->value && a->typed[1] != '-' && a->typed[2] == '=')
        a->value = a->typed + 3;
    return c;
}

const char *cli_args_extra(const cli_args *a, int k)
{
    return optind + k < a->argc ? a->argv[optind + k] : NULL;
}

void cli_args_skip(cli_args *a, int n)
{
    optind = optind + n < a->argc ? optind + n : a->argc;
}

int cli_parse_double(const char *s, double *out)
{
    char *end;
    double d = strtod(s, &end);
    if (end == s || *end || !isfinite(d))
        return -1;
    *out = d;
    return 0;
}

int cli_usage_error(const char *cmd, void (*usage_line)(FILE *), const char *msg, const char *arg)
{
    fprintf(stderr, "kiri %s: %s%s%s\n", cmd, msg, arg ? " " : "", arg ? arg : "");
    usage_line(stderr);
    return CLI_USAGE;
}

void cli_print_error(const kiri_error *err)
{
    char buf[1200];
    kiri_error_format(err, buf, sizeof buf);
    fprintf(stderr, "kiri: %s\n", buf);
}
