# Shell functions shared by the scripts in scripts/ and .ci/ that run a grasplab server; source it
# from the repository's root (`. scripts/lib.sh`). It defines functions and runs nothing.

# listening_address LOG [SECONDS]: prints the base URL that `grasplab serve`, started in the
# background with its stderr going to LOG, gives in its `listening on` line, waiting up to SECONDS
# (default 10) for it; if none comes, copies LOG to stderr and fails.
listening_address() {
    local log=$1 seconds=${2:-10} base
    for _ in $(seq $((seconds * 10))); do
        base=$(sed -n 's/^listening on //p' "$log" | head -1)
        if [ -n "$base" ]; then
            printf '%s\n' "$base"
            return 0
        fi
        sleep 0.1
    done
    cat "$log" >&2
    return 1
}
