#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Every source, header, kernel, script and CMake file of the repository (tracked, or new and not
# ignored) names its licence with an SPDX identifier in its first lines.  Lists the files that
# lack one and fails.  With --fix, adds the line to them instead, in each file's comment syntax
# (after a #! line), keeping their permissions.
#
# Not checked, because they cannot or must not hold a comment: the fuzz corpus (inputs read byte
# for byte), JSON (presets: no comment syntax), images and generated figures, the ABI baseline
# (written by abidw), the Debian copyright and changelog templates (strict formats), and
# documentation (Markdown, LICENSE, CITATION.cff).
# Usage: check-spdx.sh [--fix]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
license="Apache-2.0"
fix=0
case "${1:-}" in
  --fix) fix=1 ;;
  "") ;;
  *) echo "usage: check-spdx.sh [--fix]" >&2; exit 2 ;;
esac

# The comment that carries the identifier, by file name; empty: the file is not checked.
comment_for() {
  local path="$1"
  case "$path" in
    tests/fuzz/corpus/*) return ;;
    *.cpp | *.hpp | *.cc | *.cl) echo "// %s" ;;
    *.c | *.h | *.h.in | *.map) echo "/* %s */" ;;
    CMakeLists.txt | */CMakeLists.txt | *.cmake | *.sh | *.py | *.suppr | .gitignore | */.gitignore) echo "# %s" ;;
    *)
      # Scripts without an extension (.ci/run) are known by their #! line.
      if head -c 2 "$path" 2>/dev/null | grep -q '^#!'; then echo "# %s"; fi ;;
  esac
}

missing=()
while IFS= read -r -d '' path; do
  [ -f "$path" ] || continue
  style="$(comment_for "$path")"
  [ -n "$style" ] || continue
  head -n 5 "$path" | grep -q 'SPDX-License-Identifier: [A-Za-z0-9.+-]' && continue
  missing+=("$path")
done < <(git ls-files -z --cached --others --exclude-standard)

if ((${#missing[@]} == 0)); then
  echo "check-spdx: every checked file names its licence"
  exit 0
fi

if ((fix == 0)); then
  echo "check-spdx: no SPDX-License-Identifier in the first 5 lines of:" >&2
  printf '  %s\n' "${missing[@]}" >&2
  echo "run tools/check-spdx.sh --fix to add '$license' to them" >&2
  exit 1
fi

for path in "${missing[@]}"; do
  # shellcheck disable=SC2059  # the style is the format
  line="$(printf "$(comment_for "$path")" "SPDX-License-Identifier: $license")"
  tmp="$(mktemp)"
  if head -c 2 "$path" | grep -q '^#!'; then
    { head -n 1 "$path"; echo "$line"; tail -n +2 "$path"; } > "$tmp"
  else
    { echo "$line"; cat "$path"; } > "$tmp"
  fi
  cat "$tmp" > "$path"  # in place: the mode and links stay
  rm -f "$tmp"
  echo "check-spdx: added to $path"
done
