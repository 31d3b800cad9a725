/* main.c - the `kiri` command: dispatch to a subcommand.
 * Every subcommand lives in its own cli_<name>.c. */
#include "cli/cli.h"

#include <stdio.h>
#include <stdlib.h>
#include <malloc.h>
#include <string.h>

#define KIRI_VERSION "0.1.0"

struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *synopsis;
    const char *summary;
};

static const struct command commands[] = {
    {"gen", cli_gen, "gen KIND PARAMS... -o OUT.obj", "generate a flat sheet (kiri gen --help)"},
    {"info", cli_info, "info FILE.obj", "counts, bounding box and validity of a mesh"},
    {"cut", cli_cut, "cut IN.obj PATTERN.svg... -o OUT.obj", "cut a sheet along SVG patterns"},
    {"solve", cli_solve, "solve IN.obj -o OUT.obj [--material M] ...",
     "give a sheet a material, hold and pull it, solve"},
    {"bench", cli_bench, "bench --n N [--bending] ...", "one case of the solver benchmark"},
};

static void usage(FILE *f)
{
    fprintf(f, "usage: kiri COMMAND [ARGS...]\n\n"
               "kiri designs open tiling materials (kirigami): it generates flat sheets,\n"
               "cuts them along SVG patterns and deforms them with a constraint solver.\n\n"
               "commands:\n");
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(f, "  kiri %-42s %s\n", commands[i].synopsis, commands[i].summary);
    fprintf(f, "\n  kiri --help      this text\n  kiri --version   the version\n\n"
               "exit codes: 0 success, 1 bad input, 2 usage error\n");
}

int main(int argc, char **argv)
{
    /* Keep freed memory for reuse instead of handing it back: the solver's
     * analysis allocates and frees many small arrays, and a fresh page costs
     * about 11 us to fault in on this kind of virtual machine (N=316 sheet:
     * the analysis 0.045-0.055 s -> 0.041-0.043 s, `kiri bench --n 316`,
     * three runs each, before the library had its own arena). Fresh blocks
     * of 16 KB and more now come from the library's huge-page arena and
     * mappings (src/base/alloc.c); this keeps the smaller ones and growing arrays
     * on malloc's heap. */
    mallopt(M_MMAP_THRESHOLD, 2 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    if (argc < 2) {
        usage(stderr);
        return CLI_USAGE;
    }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        usage(stdout);
        return CLI_OK;
    }
    if (!strcmp(argv[1], "--version") || !strcmp(argv[1], "-V")) {
        printf("kiri %s\n", KIRI_VERSION);
        return CLI_OK;
    }
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "kiri: unknown command '%s' (try kiri --help)\n", argv[1]);
    return CLI_USAGE;
}
