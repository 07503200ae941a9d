#!/usr/bin/env bash
# ci-matrix.sh — the CI matrix (run by .ci/run after `make test`): each build in its own
# build-ci-* directory, the `fast` tests in each, stopping at the first failure, one timing
# line per stage. The stored answers (label answers, part of fast) compare the exact state
# hash per build tag; each stage prints what the checker said about it.
#   scripts/ci-matrix.sh [STAGE...]   stages: gcc-debug clang-release clang-debug asan format
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
export OMP_WAIT_POLICY=passive # two tests at a time on two cores (see Makefile)
SF_WITH_CI=1 ./scripts/install-deps.sh

stage() { # stage NAME COMMAND... : runs it, prints "ci: NAME ... s"
  local name=$1 t0=$SECONDS
  shift
  echo "ci: ---- $name"
  if ! "$@"; then
    echo "ci: FAILED $name after $((SECONDS - t0)) s"
    exit 1
  fi
  echo "ci: stage $name passed in $((SECONDS - t0)) s"
}

hashes() { # what check_answer said about the state hash (from ctest's log): "N compared,
  # 0 differ" includes the hash when one is stored for the build tag; a tag without one is
  # reported with its value. The checker's own test (a perturbed answer) is left out.
  local log=$1/Testing/Temporary/LastTest.log
  awk '/ Testing: / { skip = /detects_a_0.1_percent/ }
       !skip && /state_hash|: [0-9]+ compared, [0-9]+ differ/ { print "ci:   " $0 }' "$log" || true
}

build_and_test() { # build_and_test DIR CC CMAKE-ARGS...
  local dir=$1 cc=$2
  shift 2
  mkdir -p "$dir"
  CC=$cc cmake -S . -B "$dir" -DSF_WERROR=ON "$@" >"$dir/ci-configure.log" 2>&1 ||
    { cat "$dir/ci-configure.log"; return 1; }
  cmake --build "$dir" -j "$JOBS" >"$dir/ci-build.log" 2>&1 || { tail -50 "$dir/ci-build.log"; return 1; }
  (cd "$dir" && ctest --output-on-failure -j "$JOBS" -L fast) || return 1
  hashes "$dir"
}

gcc_debug() {     # -O0, FP exception traps, poisoned arena (SF_ARENA_POISON, default in Debug)
  build_and_test build-ci-gcc-debug gcc -DCMAKE_BUILD_TYPE=Debug -DSF_BENCH=OFF
}
clang_release() { # the benchmarks too: they are compiled by no other clang stage
  build_and_test build-ci-clang-release clang -DCMAKE_BUILD_TYPE=Release
}
clang_debug() {   # the same traps and poisoned arena under clang
  build_and_test build-ci-clang-debug clang -DCMAKE_BUILD_TYPE=Debug -DSF_BENCH=OFF
}
asan() {          # gcc, RelWithDebInfo, ASan+UBSan (the README's make test-asan)
  make test-asan && hashes build-asan
}
format() {        # expected to fail until the tree is reformatted once
  ./scripts/check-format.sh
}

stages=("$@")
[ ${#stages[@]} -gt 0 ] || stages=(gcc-debug clang-release clang-debug asan format)
for s in "${stages[@]}"; do
  case $s in
    gcc-debug) stage gcc-debug gcc_debug ;;
    clang-release) stage clang-release clang_release ;;
    clang-debug) stage clang-debug clang_debug ;;
    asan) stage asan asan ;;
    format) stage format format ;;
    *) echo "ci-matrix: unknown stage '$s'" >&2; exit 2 ;;
  esac
done
