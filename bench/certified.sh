#!/usr/bin/env bash
# Issue #12's before/after benchmark: builds ratmotion at COMMIT (default: the last commit
# before the certified bound) in a temporary worktree, the current tree as it is, and runs
# bench/certified.py on both side by side (writes bench/CERTIFIED.md). Not run by CI.
#
#   bash bench/certified.sh [COMMIT] [--reps N]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/.." && pwd)"
commit="${1:-7b5d110}"
shift || true
tree="$(mktemp -d)"
trap 'git -C "$root" worktree remove --force "$tree" >/dev/null 2>&1 || true' EXIT
git -C "$root" worktree add -q --detach "$tree" "$commit"
(cd "$tree" && CARGO_TARGET_DIR="$tree/target" cargo build --release -q)
(cd "$root" && cargo build --release --locked -q)
python3 "$here/certified.py" "$tree/target/release/ratmotion" "$root/target/release/ratmotion" "$@"
