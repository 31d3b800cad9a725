/* tui.h - the terminal front end's entry points, for the command line:
 * `kiri tui SCENE.yaml`, `kiri SCENE.yaml`, and `kiri` alone on a terminal. */
#ifndef KIRI_TUI_H
#define KIRI_TUI_H

#include <stddef.h>

/* `kiri tui SCENE.yaml`: argv[0] is the command's name ("tui", or "kiri"
 * for `kiri SCENE.yaml`), then the scene. Returns the exit code: 0 quit
 * with q, 1 the terminal could not be set up, 2 usage (not a terminal, no
 * scene). */
int tui_main(int argc, char **argv);

/* Whether a command-line word names a scene file (ends in .yaml or .yml). */
int tui_is_scene_name(const char *word);

/* The bundled default example (examples/paper-pull.yaml beside the source
 * tree the running binary was built in: found by walking up from the
 * binary's folder) into buf; 0 found, -1 not. */
int tui_default_scene(char *buf, size_t size);

#endif
