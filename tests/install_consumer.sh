#!/usr/bin/env bash
# Installs the build tree BUILD into a temporary prefix with `cmake --install`,
# builds tests/consumer against it with find_package(compasscal), runs it, and
# checks that the installed CLI answers.  Usage: install_consumer.sh SRC BUILD
set -euo pipefail
src="$1"; build="$2"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -x "$work/prefix/bin/compasscal"
test -f "$work/prefix/include/compasscal/core/conventions.h"
gen=(); command -v ninja > /dev/null && gen=(-G Ninja)
cmake -S "$src/tests/consumer" -B "$work/build" "${gen[@]}" \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > "$work/configure.log" \
  || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/build" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
"$work/build/consumer"
"$work/prefix/bin/compasscal" --help > /dev/null
echo "install_consumer: installed library, headers, package config and CLI work"
