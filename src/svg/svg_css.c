/* svg_css.c - class rules from <style> sheets and `prop: value` declarations,
 * the subset of CSS the SVG reader needs to find stroke, fill and display. */
#include "svg/svg_css.h"

#include <string.h>

#include "base/alloc.h"
#include "base/error.h"

static int css_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f'; }

static int name_char(char c)
{
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_';
}

static char *dup_range(const char *a, size_t len)
{
    char *d = kiri_malloc(len + 1);
    if (d) {
        memcpy(d, a, len);
        d[len] = '\0';
    }
    return d;
}

void svgc_free(svgc_sheet *sh)
{
    if (!sh)
        return;
    for (size_t i = 0; i < sh->n; i++) {
        kiri_free(sh->rules[i].cls);
        kiri_free(sh->rules[i].decls);
    }
    kiri_free(sh->rules);
    memset(sh, 0, sizeof *sh);
}

static int add_rule(svgc_sheet *sh, const char *cls, size_t clen, const char *body, size_t blen)
{
    if (kiri_grow((void **)&sh->rules, &sh->cap, sh->n + 1, sizeof *sh->rules))
        return KIRI_ERR_NOMEM;
    svgc_rule *r = &sh->rules[sh->n];
    r->cls = dup_range(cls, clen);
    r->decls = dup_range(body, blen);
    if (!r->cls || !r->decls) {
        kiri_free(r->cls);
        kiri_free(r->decls);
        return KIRI_ERR_NOMEM;
    }
    sh->n++;
    return KIRI_OK;
}

/* Skip an @-rule starting at s[i]: up to its ';', or past its balanced block. */
static size_t skip_at_rule(const char *s, size_t i)
{
    int depth = 0;
    for (; s[i]; i++) {
        if (s[i] == ';' && depth == 0)
            return i + 1;
        if (s[i] == '{')
            depth++;
        else if (s[i] == '}' && --depth <= 0)
            return i + 1;
    }
    return i;
}

int svgc_parse(svgc_sheet *sh, const char *text)
{
    int st = KIRI_OK;
    size_t len = strlen(text), n = 0;
    char *s = kiri_malloc(len + 1);
    if (!s)
        return KIRI_ERR_NOMEM;
    /* drop comments */
    for (size_t i = 0; i < len;) {
        if (text[i] == '/' && text[i + 1] == '*') {
            const char *e = strstr(text + i + 2, "*/");
            i = e ? (size_t)(e - text) + 2 : len;
            s[n++] = ' ';
        } else {
            s[n++] = text[i++];
        }
    }
    s[n] = '\0';
    size_t i = 0;
    while (s[i]) {
        while (css_space(s[i]))
            i++;
        if (!s[i])
            break;
        if (s[i] == '@') {
            i = skip_at_rule(s, i);
            continue;
        }
        const char *open = strchr(s + i, '{');
        if (!open)
            break;
        const char *close = strchr(open + 1, '}');
        size_t body = (size_t)(open + 1 - s);
        size_t blen = close ? (size_t)(close - (open + 1)) : strlen(open + 1);
        /* each selector of the list that is a lone class */
        size_t j = i, sel_end = (size_t)(open - s);
        while (j < sel_end) {
            size_t k = j;
            while (k < sel_end && s[k] != ',')
                k++;
            size_t a = j, z = k;
            while (a < z && css_space(s[a]))
                a++;
            while (z > a && css_space(s[z - 1]))
                z--;
            if (z - a >= 2 && s[a] == '.') {
                size_t q = a + 1;
                while (q < z && name_char(s[q]))
                    q++;
                if (q == z && (st = add_rule(sh, s + a + 1, z - a - 1, s + body, blen)))
                    goto out;
            }
            j = k + 1;
        }
        i = close ? (size_t)(close - s) + 1 : body + blen;
    }
out:
    kiri_free(s);
    return st;
}

int svgc_decl_get(const char *decls, const char *prop, char *buf, size_t size)
{
    int found = 0;
    size_t plen = strlen(prop);
    const char *p = decls;
    while (*p) {
        const char *end = strchr(p, ';');
        if (!end)
            end = p + strlen(p);
        const char *colon = memchr(p, ':', (size_t)(end - p));
        if (colon) {
            const char *a = p, *z = colon;
            while (a < z && css_space(*a))
                a++;
            while (z > a && css_space(z[-1]))
                z--;
            if ((size_t)(z - a) == plen && !strncmp(a, prop, plen)) {
                const char *v = colon + 1, *w = end;
                while (v < w && css_space(*v))
                    v++;
                while (w > v && css_space(w[-1]))
                    w--;
                if (w - v >= 10 && !strncmp(w - 10, "!important", 10)) {
                    w -= 10;
                    while (w > v && css_space(w[-1]))
                        w--;
                }
                size_t len = (size_t)(w - v);
                if (len >= size)
                    len = size - 1;
                memcpy(buf, v, len);
                buf[len] = '\0';
                found = 1;
            }
        }
        p = *end ? end + 1 : end;
    }
    return found;
}

/* Is name one of the whitespace-separated tokens of cls? */
static int has_class(const char *cls, const char *name)
{
    size_t nlen = strlen(name);
    const char *p = cls;
    while (*p) {
        while (css_space(*p))
            p++;
        const char *q = p;
        while (*q && !css_space(*q))
            q++;
        if ((size_t)(q - p) == nlen && nlen && !strncmp(p, name, nlen))
            return 1;
        p = q;
    }
    return 0;
}

int svgc_lookup(const svgc_sheet *sh, const char *cls, const char *prop, char *buf, size_t size)
{
    for (size_t i = sh->n; i-- > 0;)
        if (has_class(cls, sh->rules[i].cls) && svgc_decl_get(sh->rules[i].decls, prop, buf, size))
            return 1;
    return 0;
}
