#!/bin/bash
# cmake --install into a fresh prefix; the installed lucent, run from an empty folder, finds the
# shipped protocols and stimulus sets (core/resources.h) and the documents are in place.
#   install_test.sh BUILD_DIR CMAKE
set -euo pipefail
build=$1
cmake=${2:-cmake}
prefix=$(mktemp -d /tmp/lucent-install.XXXXXX)
work=$(mktemp -d /tmp/lucent-install-run.XXXXXX)
trap 'rm -rf "$prefix" "$work"' EXIT
"$cmake" --install "$build" --prefix "$prefix/usr" >/dev/null
for f in bin/lucent share/lucent/protocols/printed-texture-study.toml share/lucent/protocols/paired-texture.toml \
         share/lucent/stimuli/default.toml share/doc/lucent/LICENSE share/doc/lucent/CITATION.cff; do
  [ -e "$prefix/usr/$f" ] || { echo "not installed: $f"; exit 1; }
done
[ ! -e "$prefix/usr/share/lucent/stimuli/build" ] || { echo "a build folder was installed"; exit 1; }
cd "$work"
out=$("$prefix/usr/bin/lucent" session protocols/printed-texture-study.toml --participant p1 --db s.db --simulate 1)
grep -q "finished: 120 responses" <<<"$out" || { echo "$out"; exit 1; }
out=$("$prefix/usr/bin/lucent" stimuli status stimuli/default.toml)
grep -q "stimuli/build/default" <<<"$out" || { echo "$out"; exit 1; }
# A path that exists nowhere is named as given.
if "$prefix/usr/bin/lucent" session protocols/none.toml --participant p1 --db s.db --simulate 1 2>err.txt; then
  echo "a missing protocol was accepted"; exit 1
fi
grep -q "protocols/none.toml" err.txt || { cat err.txt; exit 1; }
echo "installed tree works from $work"
