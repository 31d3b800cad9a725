/* tui_draw.c - the screen: the meshes, patterns and constraint-sets panes
 * on the left, the braille preview on the right, then the status line, the
 * error line and the key hint; `?` lays the key list over it. Everything is
 * clipped to the window, whatever its size. */
#include "tui/tui_int.h"

#include <curses.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { C_BOUNDARY = 1, C_FIXED, C_HANDLE, C_ERROR, C_HEAD, C_NOTE };

/* Text at y, x, cut to w columns and to the window. */
static void put(int y, int x, int w, attr_t attr, const char *s)
{
    if (y < 0 || y >= LINES || x < 0 || x >= COLS || w <= 0)
        return;
    if (x + w > COLS)
        w = COLS - x;
    attrset(attr);
    mvaddnstr(y, x, s, w);
    attrset(A_NORMAL);
}

/* A whole row of w columns: s padded with blanks. */
static void row(int y, int x, int w, attr_t attr, const char *s)
{
    char buf[512];
    if (w <= 0)
        return;
    if (w > (int)sizeof buf - 1)
        w = (int)sizeof buf - 1;
    snprintf(buf, sizeof buf, "%-*.*s", w, w, s);
    put(y, x, w, attr, buf);
}

static attr_t pair(const tui_view *v, int p) { return v->colors ? COLOR_PAIR(p) : A_NORMAL; }

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

static const char *preset_name(int p)
{
    return p == PD_PRESET_DRAFT ? "draft" : p == PD_PRESET_EXACT ? "exact" : "normal";
}

/* One pane: a header and its rows from v->top, the selected one reversed
 * when the pane has the focus. */
typedef void (*row_fn)(const tui_snap *s, size_t i, char *buf, size_t size);

static void pane(const tui_snap *s, tui_view *v, int id, const char *title, size_t n, row_fn fn, int y, int x,
                 int h, int w)
{
    char buf[512];
    if (h <= 0 || w <= 0)
        return;
    snprintf(buf, sizeof buf, "%s %s (%zu)", v->focus == id ? ">" : " ", title, n);
    row(y, x, w, (v->focus == id ? A_BOLD : A_NORMAL) | pair(v, C_HEAD), buf);
    int rows = h - 1;
    if (rows <= 0)
        return;
    if (v->sel[id] >= n)
        v->sel[id] = n ? n - 1 : 0;
    if (v->sel[id] < v->top[id])
        v->top[id] = v->sel[id];
    if (v->sel[id] >= v->top[id] + (size_t)rows)
        v->top[id] = v->sel[id] - (size_t)rows + 1;
    for (int r = 0; r < rows; r++) {
        size_t i = v->top[id] + (size_t)r;
        if (i >= n) {
            row(y + 1 + r, x, w, A_NORMAL, "");
            continue;
        }
        buf[0] = ' ';
        fn(s, i, buf + 1, sizeof buf - 1);
        row(y + 1 + r, x, w, i == v->sel[id] ? (v->focus == id ? A_REVERSE : A_BOLD) : A_NORMAL, buf);
    }
}

static void mesh_row(const tui_snap *s, size_t i, char *buf, size_t size)
{
    const tui_mesh_row *m = &s->meshes[i];
    snprintf(buf, size, "%-12.12s %6zu v %6zu f %3zu comp", m->name, m->vertices, m->faces, m->components);
}

static void pattern_row(const tui_snap *s, size_t i, char *buf, size_t size)
{
    const tui_pattern_row *p = &s->patterns[i];
    const char *state = "applied";
    if (s->error[0] && !strcmp(s->error_file, p->file))
        state = s->error;
    snprintf(buf, size, "%-16.16s %-7s %s", base_name(p->file), svg_mode_name(p->mode), state);
}

static void set_row(const tui_snap *s, size_t i, char *buf, size_t size)
{
    const tui_set_row *r = &s->sets[i];
    char range[48] = "";
    if (physics_set_type_has_range(r->type))
        snprintf(range, sizeof range, " %.4g..%.4g", r->lo, r->hi);
    else if (r->type == PHYSICS_SET_HANDLE)
        snprintf(range, sizeof range, " %s %.3g %.3g %.3g", r->has_to ? "to" : "move", r->move[0], r->move[1],
                 r->move[2]);
    snprintf(buf, size, "%-11.11s %-11.11s %-3s w %-8.4g %6zu%s", r->name, physics_set_type_name(r->type),
             r->enabled ? "on" : "off", r->weight, r->elements, range);
}

/* ---- the preview -------------------------------------------------------------- */

static void preview(const tui_snap *s, tui_view *v, int y, int x, int h, int w)
{
    char head[128];
    snprintf(head, sizeof head, " preview  yaw %.0f pitch %.0f zoom %.2g", v->yaw, v->pitch, v->zoom);
    row(y, x, w, pair(v, C_HEAD), head);
    int ch = h - 1, cw = w;
    if (ch <= 0 || cw <= 0 || !s->nv)
        return;
    tui_canvas c;
    double *q = malloc(2 * s->nv * sizeof *q);
    if (!q || tui_canvas_init(&c, cw, ch)) {
        free(q);
        return;
    }
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (size_t i = 0; i < s->nv; i++)
        for (int k = 0; k < 3; k++)
            if (isfinite(s->x[3 * i + k])) {
                lo[k] = fmin(lo[k], s->x[3 * i + k]);
                hi[k] = fmax(hi[k], s->x[3 * i + k]);
            }
    double ctr[3], cy = cos(v->yaw * M_PI / 180), sy = sin(v->yaw * M_PI / 180);
    double cp = cos(v->pitch * M_PI / 180), sp = sin(v->pitch * M_PI / 180), ex = 0, ey = 0;
    for (int k = 0; k < 3; k++)
        ctr[k] = lo[k] <= hi[k] ? 0.5 * (lo[k] + hi[k]) : 0;
    for (size_t i = 0; i < s->nv; i++) {
        double X = s->x[3 * i] - ctr[0], Y = s->x[3 * i + 1] - ctr[1], Z = s->x[3 * i + 2] - ctr[2];
        double x1 = X * cy - Y * sy, y1 = X * sy + Y * cy;
        double y2 = y1 * cp - Z * sp;
        q[2 * i] = x1, q[2 * i + 1] = y2;
        if (isfinite(x1) && isfinite(y2))
            ex = fmax(ex, fabs(x1)), ey = fmax(ey, fabs(y2));
    }
    double sc = fmin(ex > 0 ? (cw - 0.5) / ex : HUGE_VAL, ey > 0 ? (2 * ch - 0.5) / ey : HUGE_VAL);
    if (!isfinite(sc))
        sc = 1;
    sc *= 0.95 * v->zoom;
    for (size_t i = 0; i < s->nv; i++)
        q[2 * i] = cw + q[2 * i] * sc, q[2 * i + 1] = 2.0 * ch - q[2 * i + 1] * sc;
    for (size_t e = 0; e < s->ne; e++) {
        uint32_t a = s->edges[2 * e], b = s->edges[2 * e + 1];
        if (a >= s->nv || b >= s->nv)
            continue;
        tui_canvas_line(&c, q[2 * a], q[2 * a + 1], q[2 * b], q[2 * b + 1], s->eboundary[e] ? C_BOUNDARY : 0);
    }
    for (size_t i = 0; i < s->nv; i++)
        if (s->vmark[i])
            tui_canvas_dot(&c, q[2 * i], q[2 * i + 1], s->vmark[i] == 1 ? C_FIXED : C_HANDLE);
    for (int r = 0; r < ch && y + 1 + r < LINES; r++)
        for (int k = 0; k < cw && x + k < COLS; k++) {
            size_t i = (size_t)r * (size_t)cw + (size_t)k;
            uint8_t bits = c.bits[i], cls = c.cls[i];
            char g[4] = " ";
            attr_t at = A_NORMAL;
            if (bits && v->utf8)
                tui_braille_utf8(bits, g);
            else if (bits)
                g[0] = cls == C_BOUNDARY ? '#' : '.';
            if (cls == C_FIXED || cls == C_HANDLE) {
                if (v->colors) {
                    at = COLOR_PAIR(cls) | A_BOLD;
                } else { /* no colour: a glyph of their own */
                    g[0] = cls == C_FIXED ? '*' : '+', g[1] = 0;
                    at = A_BOLD;
                }
            } else if (cls == C_BOUNDARY) {
                at = v->colors ? COLOR_PAIR(C_BOUNDARY) : A_BOLD;
            }
            attrset(at);
            mvaddstr(y + 1 + r, x + k, g);
        }
    attrset(A_NORMAL);
    tui_canvas_free(&c);
    free(q);
}

/* ---- the whole screen ------------------------------------------------------- */

static const char *const help_lines[] = {
    "keys",
    "  Tab, h l, Left Right  next / previous pane",
    "  j k, Down Up          next / previous item",
    "  + -                   the selected set's weight x2 / /2",
    "  [ ]                   its range narrower / wider (0.01 each side)",
    "  space                 the set on / off",
    "  H L, J K, PgUp PgDn   a handle set's target -x +x, -y +y, +z -z",
    "                        (1/50 of the sheet's size)",
    "  < >  ^ v  (Shift+arrows)  turn the preview; z Z zoom in / out",
    "  p                     the next preset (draft, normal, exact)",
    "  a                     acceleration on / off",
    "  r                     solve again from the rest shape",
    "  e                     export now (the scene's export:)",
    "  w                     write the tuned values into the scene file",
    "  ?                     this help (any key closes it)",
    "  q                     quit",
    "The pattern and scene files are watched: save them in your editor.",
};

static void help(const tui_view *v)
{
    int n = (int)(sizeof help_lines / sizeof help_lines[0]);
    int w = 70 < COLS - 2 ? 70 : COLS - 2, h = n + 2 < LINES ? n + 2 : LINES;
    int y = (LINES - h) / 2, x = (COLS - w) / 2;
    if (w <= 0 || h <= 0)
        return;
    for (int r = 0; r < h; r++) {
        const char *s = r >= 1 && r - 1 < n ? help_lines[r - 1] : "";
        char buf[128];
        snprintf(buf, sizeof buf, " %s", s);
        row(y + r, x, w, (r == 1 ? A_BOLD : A_NORMAL) | pair(v, C_HEAD) | A_REVERSE, buf);
    }
}

void tui_draw(const tui_snap *s, tui_view *v, const char *scene_path)
{
    int H = LINES, W = COLS;
    char buf[1600];
    if (v->zoom <= 0)
        v->zoom = 1;
    erase();
    if (H <= 0 || W <= 0)
        return;
    snprintf(buf, sizeof buf, " kiri  %s%s%s%s", scene_path, s->busy ? "  [solving]" : "",
             s->note[0] ? "  - " : "", s->note);
    row(0, 0, W, A_BOLD, buf);
    /* the bottom: status (two lines where there is room), error, hint */
    int two = H >= 12, body = H - 4 - two;
    if (H >= 2) {
        char last[240];
        snprintf(last, sizeof last, "last change ran %s in %.3g ms", s->last_stages, s->last_ms);
        snprintf(
            buf, sizeof buf, " %s %s accel %s | solve %ld %s | it %d E %.4g viol %.3g %.3g ms/it%s%s",
            s->dynamic ? "dynamic" : "static", preset_name(s->preset), s->accel ? "on" : "off", s->solves,
            s->busy                        ? "solving"
            : s->stop == PD_STOP_CONVERGED ? "converged"
                                           : pd_stop_name(s->stop),
            s->iteration, s->energy, s->max_violation, s->ms_per_iter, two ? "" : " | ", two ? "" : last);
        int y = H - (H >= 4 ? 3 + two : 1);
        row(y, 0, W, A_REVERSE, buf);
        if (two) {
            snprintf(buf, sizeof buf, " %s", last);
            row(y + 1, 0, W, A_REVERSE, buf);
        }
    }
    if (H >= 3) {
        snprintf(buf, sizeof buf, " %s%s", s->error[0] ? "error: " : "", s->error);
        row(H - 2, 0, W, s->error[0] ? pair(v, C_ERROR) | A_BOLD : A_NORMAL, buf);
    }
    if (H >= 4)
        row(H - 1, 0, W, A_DIM,
            " ?:help Tab:pane jk:item +-:weight []:range spc:on/off HJKL:move p:preset "
            "a:accel r:rest e:export w:write q:quit");
    if (body > 0) {
        int lw = W < 50 ? W : W * 11 / 20;
        if (lw > 60)
            lw = 60;
        int pw = W - lw - 1;
        int hm = (int)s->nmeshes + 1, hp = (int)s->npatterns + 1, q = body / 4 > 2 ? body / 4 : 2;
        if (hm > q)
            hm = q;
        if (hp > q)
            hp = q;
        if (hm > body)
            hm = body;
        if (hp > body - hm)
            hp = body - hm;
        int hs = body - hm - hp;
        pane(s, v, 0, "meshes", s->nmeshes, mesh_row, 1, 0, hm, lw);
        pane(s, v, 1, "patterns", s->npatterns, pattern_row, 1 + hm, 0, hp, lw);
        pane(s, v, 2, "constraint sets", s->nsets, set_row, 1 + hm + hp, 0, hs, lw);
        if (pw >= 4)
            preview(s, v, 1, lw + 1, body, pw);
    }
    if (v->help)
        help(v);
}
