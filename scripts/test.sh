#!/bin/sh
# The whole test suite: installs what is missing (scripts/setup.sh), then
# checks formatting, lints, docs, the CPU-only build, and runs every test
# (GPU tests on lavapipe with the Khronos validation layer on).
set -eu
cd "$(dirname "$0")/.."
./scripts/setup.sh
export CARGO_TERM_COLOR=never
cargo fmt --check
cargo clippy --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --quiet
cargo test --no-default-features --quiet
cargo test --quiet
echo "all tests passed"
