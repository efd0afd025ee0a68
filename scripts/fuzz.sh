#!/bin/bash
# scripts/fuzz.sh TARGET SECONDS [libFuzzer options...]
#
# Fuzzes one of Lucent's parsers (tests/fuzz/fuzz_TARGET.cpp: protocol, stimulus, set, responses,
# gltf, mesh, image) for SECONDS under ASan + UBSan: builds the `fuzz` preset's fuzz_TARGET with
# clang, starts from the target's seeds (tests/fuzz/seeds/TARGET and the shipped files of that
# kind) and the corpus earlier runs grew (build/fuzz/corpus/TARGET, not in the repository), and
# prints libFuzzer's final statistics (the executions run). An input that crashes, leaks or hangs
# is written to tests/fuzz/regressions/TARGET/, which the normal suite then runs every time
# (FuzzRegressions.TARGET): fix the bug, keep the file.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
  echo "usage: scripts/fuzz.sh TARGET SECONDS [libFuzzer options]" >&2
  echo "targets: protocol stimulus set responses gltf mesh image" >&2
  exit 2
fi
target=$1 seconds=$2
shift 2
case "$target" in
  protocol) shipped=(protocols/*.toml) ;;
  stimulus) shipped=(stimuli/examples/*.toml) ;;
  set) shipped=(stimuli/*.toml) ;;
  responses|gltf|mesh|image) shipped=() ;;
  *) echo "scripts/fuzz.sh: unknown target '$target'" >&2; exit 2 ;;
esac
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz --target "fuzz_$target" -j"$(nproc)"
corpus="build/fuzz/corpus/$target"
regressions="tests/fuzz/regressions/$target"
mkdir -p "$corpus" "$regressions"
cp tests/fuzz/seeds/"$target"/* "$corpus"/
for f in "${shipped[@]}"; do cp "$f" "$corpus/shipped-$(basename "$f")"; done
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:${UBSAN_OPTIONS:-}"
export LSAN_OPTIONS="suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0:${LSAN_OPTIONS:-}"  # third parties' own leaks
"build/fuzz/bin/fuzz_$target" "$corpus" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$regressions/" -print_final_stats=1 "$@"
rmdir "$regressions" 2> /dev/null || true  # nothing found: no empty folder left behind
