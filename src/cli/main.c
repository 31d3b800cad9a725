/* main.c - the `kiri` command: dispatch to a subcommand.
 * Every subcommand lives in its own cli_<name>.c; what they share is in
 * cli_args.c. */
#include "cli/cli.h"
#include "tui/tui.h"

#include <stdio.h>
#include <stdlib.h>
#include <malloc.h>
#include <string.h>
#include <unistd.h>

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
    {"watch", cli_watch, "watch SCENE.yaml [--debounce MS] ...",
     "re-solve and export each time the scene's files are saved"},
    {"bench", cli_bench, "bench --n N [--bending] ...", "one case of the solver benchmark"},
    {"tui", tui_main, "tui SCENE.yaml", "the live front end (also kiri SCENE.yaml)"},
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
    /* glibc's malloc, set for the solver's way of allocating: an analysis
     * allocates and frees many arrays, and memory handed back to the kernel
     * has to be faulted in page by page when the next array takes it.
     * Blocks under 2 MB come from the heap rather than a mapping of their
     * own, and freed memory stays in the heap for reuse (trimmed only past
     * 512 MB); fixed thresholds also stop glibc adjusting them as it runs.
     * kiri_malloc is plain malloc, so this covers every allocation of the
     * library but the solver's few kiri_huge_alloc arrays, which have
     * mappings of their own. It lives here, not in the library: a program
     * linking libkiri keeps its own allocator settings. */
    mallopt(M_MMAP_THRESHOLD, 2 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    if (argc < 2) {
        /* on a terminal, kiri alone opens the bundled example */
        char scene[4096];
        if (isatty(STDIN_FILENO) && isatty(STDOUT_FILENO) && !tui_default_scene(scene, sizeof scene)) {
            char *targv[] = {argv[0], scene, NULL};
            return tui_main(2, targv);
        }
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
    /* The first word picks the command; every option after it is the
     * command's own (each reads them with getopt_long from its name on), so
     * kiri's own options are only ever that first word. */
    for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (!strcmp(argv[1], commands[i].name))
            return commands[i].run(argc - 1, argv + 1);
    if (tui_is_scene_name(argv[1]))
        return tui_main(argc, argv);
    fprintf(stderr, "kiri: unknown command '%s' (try kiri --help)\n", argv[1]);
    return CLI_USAGE;
}
