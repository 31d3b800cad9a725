#!/bin/sh
# layout.sh - the include rule: which module may include which, and which
# files alone may include the outside libraries. Reads every #include line
# under src/, tui/ and bench/; prints each breach as FILE:LINE: why, and
# exits 1 if there is one. `make test` runs it first.
#
# Modules, each allowed the ones listed (and itself):
#   base                                  (libc only)
#   mesh, svg, solver                     base (never each other)
#   solver/linsolve                       base, solver's public solver.h
#   map                                   base, mesh, svg
#   physics                               base, mesh, solver
#   scene                                 base, mesh, svg, map, physics, solver
#   pipeline                              everything above
#   cli, tui                              pipeline and below (cli also bench, and
#                                         tui's public tui.h: main.c hands the
#                                         front end its commands; curses stays
#                                         in tui/)
#   bench                                 anything
# A header named *_int.h or *_internal.h is its folder's own.
cd "$(dirname "$0")/.." || exit 2
status=0
breach() { echo "$1: $2"; status=1; }

module_of() {
    case $1 in
    src/solver/linsolve/*) echo linsolve ;;
    src/*/*) p=${1#src/}; echo "${p%%/*}" ;;
    tui/*) echo tui ;;
    bench/*) echo bench ;;
    *) echo other ;;
    esac
}

allowed() { # module -> the modules it may include
    case $1 in
    base) echo "base" ;;
    mesh) echo "base mesh" ;;
    svg) echo "base svg" ;;
    solver) echo "base solver linsolve" ;;
    linsolve) echo "base linsolve solver.h" ;;
    map) echo "base mesh svg map" ;;
    physics) echo "base mesh solver physics" ;;
    scene) echo "base mesh svg map solver physics scene" ;;
    pipeline) echo "base mesh svg map solver physics scene pipeline" ;;
    cli) echo "base mesh svg map solver physics scene pipeline cli bench tui.h" ;;
    tui) echo "base mesh svg map solver physics scene pipeline tui" ;;
    bench) echo "any" ;;
    esac
}

# Which folder alone may include an outside library's header.
only_in() {
    case $1 in
    cholmod.h | SuiteSparse_config.h) echo "src/solver/linsolve/" ;;
    libxml/*) echo "src/svg/" ;;
    yaml.h) echo "src/scene/" ;;
    curses.h | ncurses.h | ncursesw/*) echo "tui/" ;;
    sys/inotify.h) echo "src/pipeline/" ;;
    *) echo "" ;;
    esac
}

files=$(find src tui bench -name '*.[ch]' 2>/dev/null | LC_ALL=C sort)
[ -n "$files" ] || { echo "layout: no sources found"; exit 2; }
checked=0
tmp=$(mktemp) || exit 2
trap 'rm -f "$tmp"' EXIT
for f in $files; do
    m=$(module_of "$f")
    ok=$(allowed "$m")
    [ -n "$ok" ] || { breach "$f" "not in a module folder"; continue; }
    dir=$(dirname "$f")
    grep -n '^[[:space:]]*#[[:space:]]*include' "$f" | while IFS= read -r line; do
        n=${line%%:*}
        inc=$(printf '%s' "$line" | sed -n 's/.*#[[:space:]]*include[[:space:]]*[<"]\([^>"]*\)[>"].*/\1/p')
        [ -n "$inc" ] || continue
        case $line in
        *'"'*)
            # a project header, named from src/ (or bench/)
            case $inc in
            */*) ;;
            *) echo "$f:$n: \"$inc\" must be named by its module path (mesh/mesh.h)"; continue ;;
            esac
            if [ -f "src/$inc" ]; then target="src/$inc"
            elif [ -f "$inc" ]; then target="$inc"
            else echo "$f:$n: \"$inc\" is not a project header"; continue; fi
            tm=$(module_of "$target")
            case $target in
            *_int.h | *_internal.h)
                [ "$(dirname "$target")" = "$dir" ] ||
                    echo "$f:$n: \"$inc\" is private to $(dirname "$target")"
                ;;
            esac
            [ "$ok" = any ] && continue
            hit=0
            for a in $ok; do
                [ "$a" = "$tm" ] && hit=1
                [ "$a" = solver.h ] && [ "$target" = src/solver/solver.h ] && hit=1
                [ "$a" = tui.h ] && [ "$target" = tui/tui.h ] && hit=1
            done
            [ $hit = 1 ] || echo "$f:$n: $m may not include $tm (\"$inc\")"
            ;;
        *)
            where=$(only_in "$inc")
            [ -z "$where" ] && continue
            case $f in
            "$where"*) ;;
            *) echo "$f:$n: <$inc> belongs to $where alone" ;;
            esac
            ;;
        esac
    done > "$tmp"
    if [ -s "$tmp" ]; then cat "$tmp"; status=1; fi
    checked=$((checked + 1))
done
if [ $status -eq 0 ]; then echo "layout: $checked files follow the include rule"
else echo "layout: the include rule is broken (above)"; fi
exit $status
