#!/usr/bin/env bash
# Checks that a Rust toolchain new enough for twin (rust-version 1.95) is on PATH.
# Debian's own cargo package is far older, so it cannot stand in: say what to do instead.
set -euo pipefail
if ! command -v cargo >/dev/null 2>&1; then
  echo "twin needs Rust >= 1.95 (cargo not found). Install it with rustup: https://rustup.rs" >&2
  exit 1
fi
ver=$(rustc --version | awk '{print $2}')
major=${ver%%.*}; rest=${ver#*.}; minor=${rest%%.*}
if [ "$major" -lt 1 ] || { [ "$major" -eq 1 ] && [ "$minor" -lt 95 ]; }; then
  echo "twin needs Rust >= 1.95, found $ver: run 'rustup update'" >&2
  exit 1
fi
