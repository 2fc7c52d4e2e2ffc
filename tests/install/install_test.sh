#!/usr/bin/env bash
# `cmake --install` gives a self-contained tree: the installed vmfer finds its
# plugins (and their data) relative to its own executable.
#   install_test.sh BUILD_DIR
set -euo pipefail
build="$1"
prefix="$(mktemp -d)"
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" >/dev/null
unset VMFER_PLUGIN_PATH
list="$("$prefix/bin/vmfer" plugins)"
for id in pendulum uniform random; do
  grep -q " $id " <<<"$list" || { echo "installed vmfer does not list $id"; exit 1; }
done
grep -q "$prefix/lib/vmfer/plugins/" <<<"$list" || { echo "plugins not from the install tree"; exit 1; }
"$prefix/bin/vmfer" train --set run.steps=400 --set run.warmup_steps=100 --set run.eval_every=200 \
  --set run.progress=off --out "$prefix/run" 2>/dev/null
test -s "$prefix/run/eval.csv"
if grep -q " hopper " <<<"$list"; then
  "$prefix/bin/vmfer" train --set env.plugin=hopper --set run.steps=300 --set run.warmup_steps=100 \
    --set run.eval_episodes=1 --set run.progress=off --out "$prefix/hopper" 2>/dev/null
  test -s "$prefix/hopper/eval.csv"
fi
echo "install tree works"
