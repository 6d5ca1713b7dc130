#!/usr/bin/env bash
# Coverage-guided fuzzing of the parsers that read outside input, on stable Rust, with
# AFL++ through afl.rs (cargo-afl). The targets live in fuzz/ (a crate of its own, outside
# the main build); their seed corpora in fuzz/corpus/<target>/.
#
#   scripts/fuzz.sh TARGET SECONDS   fuzz one target for SECONDS
#   scripts/fuzz.sh all SECONDS      fuzz each target for SECONDS, one after another
#   scripts/fuzz.sh minimise TARGET  replace corpus/TARGET with the smallest set of its
#                                    seeds and the last run's queue that keeps their
#                                    coverage (afl-cmin), each file named by its hash
#   scripts/fuzz.sh list             name the targets
#
# Prints executions, coverage (edges found, corpus entries) and crashes/hangs per target;
# exits 1 when a crash or hang was found (their inputs stay in fuzz/out/<target>/), 2 on a
# usage or setup error. Environment: FUZZ_TARGET_DIR (default fuzz/target; the
# instrumented build must not share a directory with the normal one, or each rebuilds the
# other), FUZZ_TIMEOUT_MS (per input, default 1000: longer is a hang), FUZZ_MEM_MB
# (default 1024), FUZZ_JOBS (targets fuzzed at once, default one per core).
set -uo pipefail
cd "$(dirname "$0")/../fuzz"

TARGETS=(protocol scene_toml plan_toml frame model_json dataset_csv plugin_reply)

usage() {
    echo "usage: scripts/fuzz.sh TARGET|all SECONDS   (targets: ${TARGETS[*]})" >&2
    exit 2
}

[ "${1:-}" = list ] && { printf '%s\n' "${TARGETS[@]}"; exit 0; }
[ $# = 2 ] || usage
target=$1
seconds=$2
minimise=0
if [ "$target" = minimise ]; then
    minimise=1
    target=$2
    seconds=1
fi
[[ "$seconds" =~ ^[1-9][0-9]*$ ]] || usage
if [ "$target" = all ] && [ "$minimise" = 0 ]; then
    selected=("${TARGETS[@]}")
else
    printf '%s\n' "${TARGETS[@]}" | grep -qx -- "$target" || usage
    selected=("$target")
fi

# cargo-afl builds AFL++ from the source it ships when it is installed.
if ! cargo afl --version >/dev/null 2>&1; then
    echo "fuzz: installing cargo-afl (AFL++ is built from source: a few minutes)" >&2
    cargo install --locked --version 0.18.2 cargo-afl || { echo "fuzz: cannot install cargo-afl" >&2; exit 2; }
fi

export CARGO_TARGET_DIR=${FUZZ_TARGET_DIR:-$PWD/target}
bins=()
for t in "${selected[@]}"; do bins+=(--bin "$t"); done
if ! cargo afl build --release --locked "${bins[@]}"; then
    echo "fuzz: the build failed" >&2
    exit 2
fi

# A container can neither change core_pattern nor the CPU governor; neither matters to
# whether a crash is seen.
export AFL_NO_UI=1 AFL_SKIP_CPUFREQ=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1 AFL_NO_AFFINITY=1

if [ "$minimise" = 1 ]; then
    queue=out/$target/default/queue
    [ -d "$queue" ] || { echo "fuzz: no queue in fuzz/$queue: run the target first" >&2; exit 2; }
    work=$(mktemp -d)
    trap 'rm -rf "$work"' EXIT
    mkdir "$work/in"
    cp "corpus/$target"/* "$work/in/"
    find "$queue" -maxdepth 1 -type f -name 'id:*' -exec cp {} "$work/in/" \;
    # The Python afl-cmin of this AFL++ release records no tuple of these binaries; the
    # awk one does.
    cmin=$(ls "$HOME"/.local/share/afl.rs/rustc-*/afl.rs-*/afl/bin/afl-cmin.awk 2>/dev/null | tail -n 1)
    [ -n "$cmin" ] || { echo "fuzz: afl-cmin.awk not found under ~/.local/share/afl.rs" >&2; exit 2; }
    PATH=$(dirname "$cmin"):$PATH AFL_PATH=$(dirname "$cmin") "$cmin" -i "$work/in" -o "$work/out" \
        -t "${FUZZ_TIMEOUT_MS:-1000}" -m "${FUZZ_MEM_MB:-1024}" \
        -- "$CARGO_TARGET_DIR/release/$target" >"$work/log" 2>&1 ||
        { cat "$work/log" >&2; exit 2; }
    rm -rf "corpus/$target"
    mkdir "corpus/$target"
    for f in "$work/out"/*; do
        cp "$f" "corpus/$target/$(sha1sum <"$f" | cut -c1-16)"
    done
    echo "fuzz: corpus/$target: $(ls "corpus/$target" | wc -l) files, $(du -sh --apparent-size "corpus/$target" | cut -f1)"
    exit 0
fi

stat() { sed -n "s/^$1 *: *//p" "$2"; }

# Runs afl-fuzz on target $1; its exit status is in out/$1.status.
fuzz_one() {
    local t=$1
    rm -rf "out/$t"
    echo "fuzz: $t for ${seconds}s" >&2
    cargo afl fuzz -i "corpus/$t" -o "out/$t" -V "$seconds" \
        -t "${FUZZ_TIMEOUT_MS:-1000}" -m "${FUZZ_MEM_MB:-1024}" \
        -- "$CARGO_TARGET_DIR/release/$t" >"out/$t.log" 2>&1
    echo $? >"out/$t.status"
}

# FUZZ_JOBS targets at once (default: one per core); each fuzzer is one process on one
# core, so on an idle machine N at once cost the wall time of one.
jobs=${FUZZ_JOBS:-$(nproc 2>/dev/null || echo 1)}
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || usage
mkdir -p out
running=0
for t in "${selected[@]}"; do
    fuzz_one "$t" &
    running=$((running + 1))
    if [ "$running" -ge "$jobs" ]; then
        wait -n
        running=$((running - 1))
    fi
done
wait

failed=0
summary=()
for t in "${selected[@]}"; do
    out=out/$t
    status=$(cat "out/$t.status" 2>/dev/null || echo "?")
    stats=$out/default/fuzzer_stats
    if [ ! -f "$stats" ]; then
        tail -n 30 "out/$t.log" >&2
        echo "fuzz: $t: afl-fuzz did not start (exit $status); its log: fuzz/out/$t.log" >&2
        summary+=("$t: did not run")
        failed=1
        continue
    fi
    crashes=$(stat saved_crashes "$stats")
    hangs=$(stat saved_hangs "$stats")
    line="$t: $(stat execs_done "$stats") execs ($(stat execs_per_sec "$stats")/s),"
    line+=" $(stat edges_found "$stats")/$(stat total_edges "$stats") edges,"
    line+=" $(stat corpus_count "$stats") paths, $crashes crashes, $hangs hangs"
    summary+=("$line")
    if [ "$crashes" != 0 ] || [ "$hangs" != 0 ]; then
        failed=1
        for f in "$out"/default/crashes/id:* "$out"/default/hangs/id:*; do
            [ -e "$f" ] && echo "fuzz: $t: fuzz/$f (replay: $CARGO_TARGET_DIR/release/$t < fuzz/$f)" >&2
        done
    fi
done

printf 'fuzz: %s\n' "${summary[@]}"
exit "$failed"
