#!/bin/sh
# calls.sh - no circle of calls between the files of a module: for the .c
# files under each folder given (default: src/solver, recursively), it
# finds the functions each file defines with external linkage, which other
# files name them, and reports every circle in that "calls into" graph as
# FILE -> FILE -> ... -> FILE. Exits 1 when there is one. `make layout`
# runs it. Usage: sh tests/calls.sh [DIR...]
cd "$(dirname "$0")/.." || exit 2
[ $# -gt 0 ] || set -- src/solver
files=$(find "$@" -name '*.c' | LC_ALL=C sort)
[ -n "$files" ] || { echo "calls: no .c files under $*"; exit 2; }
# shellcheck disable=SC2086
awk '
# Strip comments and strings, so a name in a comment is not a call.
function clean(line) {
    if (incomment) {
        if (index(line, "*/") == 0) return ""
        line = substr(line, index(line, "*/") + 2); incomment = 0
    }
    while (match(line, /\/\*/)) {
        rest = substr(line, RSTART + 2)
        if (index(rest, "*/") == 0) { line = substr(line, 1, RSTART - 1); incomment = 1; break }
        line = substr(line, 1, RSTART - 1) " " substr(rest, index(rest, "*/") + 2)
    }
    sub(/\/\/.*/, "", line)
    gsub(/"([^"\\]|\\.)*"/, "\"\"", line)
    return line
}
FNR == 1 { nf++; file[nf] = FILENAME; incomment = 0 }
{
    line = clean($0)
    text[nf] = text[nf] "\n" line
    # A definition: starts in column 0, not static, a name then "(", no ";"
    # on the line, and the body opens on this line or the next.
    if (line ~ /^[A-Za-z_]/ && line !~ /^static/ && line !~ /^(typedef|struct|enum|union|extern|return|if|for|while)[ (]/ &&
        line !~ /;[[:space:]]*$/ && match(line, /[A-Za-z_][A-Za-z_0-9]*[[:space:]]*\(/)) {
        name = substr(line, RSTART, RLENGTH); sub(/[[:space:]]*\($/, "", name)
        # the last identifier before "(" (skip the return type)
        pre = substr(line, 1, RSTART + RLENGTH - 1)
        n = split(pre, w, /[^A-Za-z_0-9]+/)
        for (k = n; k >= 1; k--) if (w[k] != "") { name = w[k]; break }
        if (!(name in owner)) owner[name] = nf
    }
}
END {
    for (f = 1; f <= nf; f++) {
        t = text[f]
        for (name in owner) {
            g = owner[name]
            if (g == f || edge[f, g]) continue
            if (match(t, "(^|[^A-Za-z_0-9])" name "[[:space:]]*\\(")) { edge[f, g] = 1 }
        }
    }
    bad = 0
    for (f = 1; f <= nf; f++) color[f] = 0
    for (f = 1; f <= nf; f++) if (!color[f]) dfs(f, 0)
    if (bad) { print "calls: the files above call each other in a circle"; exit 1 }
    print "calls: " nf " files, no circle of calls"
}
function dfs(u, depth,    v, k, path) {
    color[u] = 1; stack[depth] = u
    for (v = 1; v <= nf; v++) {
        if (!edge[u, v]) continue
        if (color[v] == 1) {
            path = ""
            for (k = 0; k <= depth; k++) if (k >= pos(v, depth)) path = path file[stack[k]] " -> "
            print path file[v]; bad = 1
        } else if (!color[v]) dfs(v, depth + 1)
    }
    color[u] = 2
}
function pos(v, depth,    k) { for (k = 0; k <= depth; k++) if (stack[k] == v) return k; return 0 }
' $files
