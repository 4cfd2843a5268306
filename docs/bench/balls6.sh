# Sourced by the benchmark scripts that take SPD's balls-6 from the
# environment: BALLS6, an NFF file of SPD's balls at size 6 (597,871
# spheres, 25 MB; not shipped in scenes/, generate it with SPD's
# `balls -s 6 -r 1` as scenes/README.md says).
#
# balls6_from_env SCRIPT: run from the caller's directory, sets `balls6` to
# BALLS6 made absolute, or to nothing when BALLS6 is unset or empty; exits
# with status 2, naming SCRIPT, when BALLS6 is not a file.
balls6_from_env() {
    balls6=${BALLS6:-}
    [ -n "$balls6" ] || return 0
    case $balls6 in /*) ;; *) balls6=$PWD/$balls6 ;; esac
    if [ ! -f "$balls6" ]; then
        echo "$1: BALLS6=$balls6 is not a file" >&2
        exit 2
    fi
}

# link_balls6: run from the repository's root, links `balls6` as
# scenes/balls-6.nff (ignored by git), so that the benchmarks name it by its
# SPD name and no machine's path reaches their results.
link_balls6() {
    [ -e scenes/balls-6.nff ] || ln -s "$balls6" scenes/balls-6.nff
}
