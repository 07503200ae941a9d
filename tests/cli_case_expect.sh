#!/bin/sh
# cli_case_expect.sh STATUS PATTERN COMMAND [ARGS...]
# Runs COMMAND and passes when its exit status is STATUS and its output (stdout and stderr
# together) matches the extended regular expression PATTERN (grep -E). Used by
# tests/cli_case.cmake for the process-level tests of `siloflow cases` and `siloflow man`.
expected=$1
pattern=$2
shift 2
out=$("$@" 2>&1)
status=$?
if [ "$status" -ne "$expected" ]; then
  printf '%s\n' "$out" | tail -n 20
  echo "FAIL: exit status $status, expected $expected: $*"
  exit 1
fi
if ! printf '%s\n' "$out" | grep -Eq -- "$pattern"; then
  printf '%s\n' "$out" | tail -n 20
  echo "FAIL: output does not match /$pattern/: $*"
  exit 1
fi
echo "ok: $* (exit $status, matches /$pattern/)"
