/* tui.c - `kiri tui SCENE.yaml`: the live loop. The terminal, the keys and
 * the file watcher run on this thread, which polls stdin, the worker's
 * wake-up pipe and the watcher together and never waits on a solve; the
 * worker (tui_worker.c) runs every pipeline call. */
#include "tui/tui.h"
#include "tui/tui_int.h"

#include "pipeline/watch.h"

#include <curses.h>
#include <errno.h>
#include <fcntl.h>
#include <langinfo.h>
#include <locale.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static volatile sig_atomic_t stop_signal;

static void on_stop(int sig) { stop_signal = sig; }

int tui_is_scene_name(const char *w)
{
    size_t n = strlen(w);
    return (n > 5 && !strcmp(w + n - 5, ".yaml")) || (n > 4 && !strcmp(w + n - 4, ".yml"));
}

int tui_default_scene(char *buf, size_t size)
{
    char exe[4096];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return -1;
    exe[n] = 0;
    for (int up = 0; up < 4; up++) {
        char *slash = strrchr(exe, '/');
        if (!slash)
            return -1;
        *slash = 0;
        if ((size_t)snprintf(buf, size, "%s/examples/paper-pull.yaml", exe[0] ? exe : "") >= size)
            return -1;
        if (!access(buf, R_OK))
            return 0;
    }
    return -1;
}

static void usage_line(FILE *f) { fprintf(f, "usage: kiri tui SCENE.yaml   (also: kiri SCENE.yaml)\n"); }

static void help_text(FILE *f)
{
    usage_line(f);
    fprintf(f, "\nThe live front end: the scene's meshes, patterns and constraint sets in\n"
               "panes, a status line, the newest error, and a braille preview of the sheet,\n"
               "re-solved as you tune the sets from the keyboard and as you save the scene\n"
               "or its patterns in your own editor. ? lists the keys; q quits.\n");
}

/* ---- the loop ------------------------------------------------------------------ */

struct ui {
    tui_app *a;
    tui_view v;
    watch *w;
    char (*watched)[TUI_PATH];
    size_t nwatched;
    unsigned long drawn;
    double step;
};

static void push(struct ui *u, tui_cmd_kind k, double v0, double v1, double v2)
{
    tui_cmd c = {0};
    c.kind = k;
    c.set = u->v.sel[2];
    c.v[0] = v0, c.v[1] = v1, c.v[2] = v2;
    tui_push(u->a, &c);
}

/* Watch what the scene reads now (the snapshot's files; before a first
 * good run, the scene file alone). */
static void update_watch(struct ui *u)
{
    tui_snap *s = &u->a->snap;
    size_t n = s->nfiles ? s->nfiles : 1;
    int same = n == u->nwatched;
    for (size_t i = 0; same && i < n; i++)
        same = !strcmp(u->watched[i], s->nfiles ? s->files[i] : u->a->scene_path);
    if (same || !u->w)
        return;
    char(*list)[TUI_PATH] = realloc(u->watched, n * sizeof *list);
    const char **ptrs = malloc(n * sizeof *ptrs);
    if (!list || !ptrs) {
        free(ptrs);
        if (list)
            u->watched = list;
        return;
    }
    u->watched = list;
    for (size_t i = 0; i < n; i++) {
        snprintf(list[i], TUI_PATH, "%s", s->nfiles ? s->files[i] : u->a->scene_path);
        ptrs[i] = list[i];
    }
    kiri_error err = {0};
    if (!watch_set_files(u->w, ptrs, n, &err))
        u->nwatched = n;
    else
        u->nwatched = 0;
    free(ptrs);
}

/* Whether a change to the scene file is our own w. */
static int own_write(struct ui *u, const char *path)
{
    struct stat sb;
    if (strcmp(path, u->a->scene_path) || stat(path, &sb))
        return 0;
    long long mt = (long long)sb.st_mtim.tv_sec * 1000000000LL + sb.st_mtim.tv_nsec;
    return u->a->snap.written_ino == (unsigned long)sb.st_ino && u->a->snap.written_mtime_ns == mt;
}

static void files_changed(struct ui *u)
{
    const char *const *ch = NULL, *const *gone = NULL;
    size_t nch = 0, ng = 0;
    kiri_error err = {0};
    if (watch_wait(u->w, WATCH_DEBOUNCE_MS, 0, &ch, &nch, &gone, &ng, &err) != WATCH_CHANGED)
        return;
    tui_cmd c = {0};
    c.kind = TUI_CMD_FILES;
    size_t len = 0;
    pthread_mutex_lock(&u->a->snap_mu);
    for (size_t i = 0; i < nch; i++) {
        if (own_write(u, ch[i]))
            continue;
        int k = snprintf(c.path + len, sizeof c.path - len, "%s%s", len ? "\n" : "", ch[i]);
        if (k > 0 && len + (size_t)k < sizeof c.path)
            len += (size_t)k;
    }
    if (ng) {
        snprintf(u->a->snap.note, sizeof u->a->snap.note, "%s is gone (the last state kept)", gone[0]);
        u->a->snap.gen++;
    }
    pthread_mutex_unlock(&u->a->snap_mu);
    if (len)
        tui_push(u->a, &c);
}

static void select_move(struct ui *u, int d)
{
    tui_snap *s = &u->a->snap;
    size_t n = u->v.focus == 0 ? s->nmeshes : u->v.focus == 1 ? s->npatterns : s->nsets;
    size_t *sel = &u->v.sel[u->v.focus];
    if (d < 0 && *sel > 0)
        (*sel)--;
    else if (d > 0 && *sel + 1 < n)
        (*sel)++;
}

/* One key; 1 to quit. */
static int key(struct ui *u, int ch)
{
    tui_view *v = &u->v;
    double step;
    pthread_mutex_lock(&u->a->snap_mu);
    step = u->a->snap.size / 50;
    pthread_mutex_unlock(&u->a->snap_mu);
    if (v->help && ch != KEY_RESIZE) {
        v->help = 0;
        return ch == 'q';
    }
    switch (ch) {
    case 'q': return 1;
    case '?': v->help = 1; break;
    case '\t': v->focus = (v->focus + 1) % 3; break;
    case KEY_BTAB: v->focus = (v->focus + 2) % 3; break;
    case 'l':
    case KEY_RIGHT: v->focus = (v->focus + 1) % 3; break;
    case 'h':
    case KEY_LEFT: v->focus = (v->focus + 2) % 3; break;
    case 'j':
    case KEY_DOWN:
        pthread_mutex_lock(&u->a->snap_mu);
        select_move(u, 1);
        pthread_mutex_unlock(&u->a->snap_mu);
        break;
    case 'k':
    case KEY_UP:
        pthread_mutex_lock(&u->a->snap_mu);
        select_move(u, -1);
        pthread_mutex_unlock(&u->a->snap_mu);
        break;
    case '+':
    case '=': push(u, TUI_CMD_WEIGHT, 2, 0, 0); break;
    case '-': push(u, TUI_CMD_WEIGHT, 0.5, 0, 0); break;
    case '[': push(u, TUI_CMD_RANGE, -0.01, 0, 0); break;
    case ']': push(u, TUI_CMD_RANGE, 0.01, 0, 0); break;
    case ' ': push(u, TUI_CMD_TOGGLE, 0, 0, 0); break;
    case 'H': push(u, TUI_CMD_MOVE, -step, 0, 0); break;
    case 'L': push(u, TUI_CMD_MOVE, step, 0, 0); break;
    case 'J': push(u, TUI_CMD_MOVE, 0, -step, 0); break;
    case 'K': push(u, TUI_CMD_MOVE, 0, step, 0); break;
    case KEY_PPAGE: push(u, TUI_CMD_MOVE, 0, 0, step); break;
    case KEY_NPAGE: push(u, TUI_CMD_MOVE, 0, 0, -step); break;
    case 'p': push(u, TUI_CMD_PRESET, 0, 0, 0); break;
    case 'a': push(u, TUI_CMD_ACCEL, 0, 0, 0); break;
    case 'r': push(u, TUI_CMD_RESTART, 0, 0, 0); break;
    case 'e': push(u, TUI_CMD_EXPORT, 0, 0, 0); break;
    case 'w': push(u, TUI_CMD_WRITE, 0, 0, 0); break;
    case '<':
    case KEY_SLEFT: v->yaw -= 15; break;
    case '>':
    case KEY_SRIGHT: v->yaw += 15; break;
    case '^':
    case KEY_SR: v->pitch += 15; break;
    case 'v':
    case KEY_SF: v->pitch -= 15; break;
    case 'z': v->zoom *= 1.25; break;
    case 'Z': v->zoom /= 1.25; break;
    default: return 0;
    }
    v->yaw = fmod(v->yaw, 360), v->pitch = fmod(v->pitch, 360);
    return 0;
}

static void redraw(struct ui *u)
{
    pthread_mutex_lock(&u->a->snap_mu);
    update_watch(u);
    tui_draw(&u->a->snap, &u->v, u->a->scene_path);
    u->drawn = u->a->snap.gen;
    pthread_mutex_unlock(&u->a->snap_mu);
    refresh();
}

static int loop(struct ui *u)
{
    int dirty = 1;
    for (;;) {
        if (stop_signal)
            return 0;
        pthread_mutex_lock(&u->a->snap_mu);
        if (u->a->snap.gen != u->drawn)
            dirty = 1;
        pthread_mutex_unlock(&u->a->snap_mu);
        if (dirty) {
            redraw(u);
            dirty = 0;
        }
        struct pollfd fds[3] = {{STDIN_FILENO, POLLIN, 0},
                                {u->a->wake_fd[0], POLLIN, 0},
                                {u->w ? watch_fd(u->w) : -1, POLLIN, 0}};
        int due = u->w ? watch_due_ms(u->w, WATCH_DEBOUNCE_MS) : -1;
        int timeout = due >= 0 && due < 1000 ? due : 1000;
        int r = poll(fds, 3, timeout);
        if (r < 0 && errno != EINTR)
            return 1;
        if (r > 0 && (fds[1].revents & POLLIN)) {
            char buf[256];
            while (read(u->a->wake_fd[0], buf, sizeof buf) > 0)
                ;
        }
        if (u->w &&
            (r == 0 || (r > 0 && (fds[2].revents & POLLIN)) || watch_due_ms(u->w, WATCH_DEBOUNCE_MS) == 0))
            files_changed(u);
        /* keys (and KEY_RESIZE, which ncurses makes of SIGWINCH) */
        int ch;
        while ((ch = getch()) != ERR) {
            dirty = 1;
            if (ch == KEY_RESIZE)
                continue;
            if (key(u, ch))
                return 0;
        }
    }
}

static int start_curses(tui_view *v)
{
    SCREEN *scr = newterm(NULL, stdout, stdin);
    if (!scr)
        return -1;
    set_term(scr);
    cbreak();
    noecho();
    nonl();
    keypad(stdscr, TRUE);
    nodelay(stdscr, TRUE);
    set_escdelay(25);
    curs_set(0);
    if (has_colors()) {
        start_color();
        use_default_colors();
        init_pair(1, COLOR_CYAN, -1);   /* boundaries */
        init_pair(2, COLOR_RED, -1);    /* fixed */
        init_pair(3, COLOR_YELLOW, -1); /* handles */
        init_pair(4, COLOR_RED, -1);    /* the error line */
        init_pair(5, COLOR_GREEN, -1);  /* headers */
        init_pair(6, COLOR_MAGENTA, -1);
        v->colors = 1;
    }
    return 0;
}

int tui_main(int argc, char **argv)
{
    const char *scene = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
            help_text(stdout);
            return 0;
        }
        if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "kiri tui: unknown option '%s'\n", argv[i]);
            usage_line(stderr);
            return 2;
        }
        if (scene) {
            fprintf(stderr, "kiri tui: one scene at a time; extra '%s'\n", argv[i]);
            usage_line(stderr);
            return 2;
        }
        scene = argv[i];
    }
    if (!scene) {
        fprintf(stderr, "kiri tui: which scene? (SCENE.yaml)\n");
        usage_line(stderr);
        return 2;
    }
    if (!isatty(STDIN_FILENO) || !isatty(STDOUT_FILENO)) {
        fprintf(stderr, "kiri tui: needs a terminal (kiri solve %s runs it headless)\n", scene);
        return 2;
    }
    if (access(scene, R_OK)) {
        fprintf(stderr, "kiri: %s: cannot read the scene file: %s\n", scene, strerror(errno));
        return 1;
    }
    setlocale(LC_ALL, "");
    static tui_app app; /* the worker and the signal handlers outlive no call */
    tui_app *a = &app;
    struct ui u = {0};
    kiri_error err = {0};
    int rc = 1;
    memset(a, 0, sizeof *a);
    a->scene_path = scene;
    pthread_mutex_init(&a->pipe_mu, NULL);
    pthread_mutex_init(&a->snap_mu, NULL);
    pthread_mutex_init(&a->q_mu, NULL);
    pthread_cond_init(&a->q_cv, NULL);
    a->wake_fd[0] = a->wake_fd[1] = -1;
    if (pipe(a->wake_fd) || fcntl(a->wake_fd[0], F_SETFL, O_NONBLOCK) ||
        fcntl(a->wake_fd[1], F_SETFL, O_NONBLOCK)) {
        fprintf(stderr, "kiri tui: %s\n", strerror(errno));
        goto out;
    }
    if (!(a->p = pipe_new(&err))) {
        fprintf(stderr, "kiri: %s\n", err.message);
        goto out;
    }
    u.a = a;
    u.w = watch_new(&err); /* without it the screen still works, unwatched */
    u.v.focus = 2;
    u.v.zoom = 1;
    const char *cs = nl_langinfo(CODESET);
    u.v.utf8 = cs && (!strcmp(cs, "UTF-8") || !strcmp(cs, "utf8"));
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    if (start_curses(&u.v)) {
        fprintf(stderr, "kiri tui: cannot set up the terminal (TERM=%s)\n",
                getenv("TERM") ? getenv("TERM") : "");
        goto out;
    }
    if (tui_worker_start(a, &err)) {
        endwin();
        fprintf(stderr, "kiri: %s\n", err.message);
        goto out;
    }
    tui_cmd c = {0};
    c.kind = TUI_CMD_LOAD;
    snprintf(c.path, sizeof c.path, "%s", scene);
    tui_push(a, &c);
    rc = loop(&u);
    tui_worker_stop(a);
    endwin();
out:
    watch_free(&u.w);
    free(u.watched);
    pipe_free(&a->p);
    tui_snap_free(&a->snap);
    free(a->q);
    free(a->touched);
    free(a->touched_what);
    for (int i = 0; i < 2; i++)
        if (a->wake_fd[i] >= 0)
            close(a->wake_fd[i]);
    return rc;
}
