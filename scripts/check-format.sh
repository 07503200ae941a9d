#!/usr/bin/env bash
# check-format.sh — checks (never rewrites) that every *.c / *.h under src include tests bench
# experiments fuzz is formatted as .clang-format says. Prints each file that would change and
# their count; exit 0 when none would, 1 otherwise. Used by .ci/run; callable alone.
#   CLANG_FORMAT=clang-format-14 scripts/check-format.sh   (another binary)
set -euo pipefail
cd "$(dirname "$0")/.."
cf=${CLANG_FORMAT:-clang-format}
if ! command -v "$cf" >/dev/null 2>&1; then
  echo "check-format: $cf not found (apt-get install clang-format)" >&2
  exit 2
fi
dirs=()
for d in src include tests bench experiments fuzz; do [ -d "$d" ] && dirs+=("$d"); done
mapfile -t files < <(find "${dirs[@]}" -type f \( -name '*.c' -o -name '*.h' \) | LC_ALL=C sort)
flagged=0
for f in "${files[@]}"; do
  if ! "$cf" --dry-run -Werror --style=file "$f" >/dev/null 2>&1; then
    echo "check-format: not formatted: $f"
    flagged=$((flagged + 1))
  fi
done
echo "check-format: $flagged of ${#files[@]} files not formatted ($("$cf" --version | head -1))"
[ "$flagged" -eq 0 ]
