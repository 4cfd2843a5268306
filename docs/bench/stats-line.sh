# Sourced by the benchmark scripts that time one `octobeam render` at a time.
# stats_line TAGS ARGS...: renders with ARGS on one thread to /dev/null with
# --stats and prints its statistics as one JSON line, without the structure
# reports, with the fields of the JSON object TAGS added (the configuration).
stats_line() {
    local tags=$1
    shift
    ./target/release/octobeam render "$@" --threads 1 --stats -o /dev/null \
        | python3 -c "import json, sys; r = json.load(sys.stdin); \
r.pop('structure'); r.pop('light_buffers', None); r.pop('shadow_beam_octree', None); r.update(json.loads(sys.argv[1])); \
print(json.dumps(r))" "$tags"
}
