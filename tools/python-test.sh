#!/usr/bin/env bash
# The Python package's suite: a fresh virtual environment, `pip install ./python[test]` against
# the libcpc built in ./build (tools/setup.sh), then pytest.  A run that collects no test fails.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_BUILD_DIR:-$root/build}"
venv="$build/python-venv"
# Blender for the add-on's headless test (Debian's, whose Python is the system one).
if ! command -v blender >/dev/null; then
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq >/dev/null
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends blender >/dev/null
fi
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/pip" install -q --upgrade pip
"$venv/bin/pip" install -q "$root/python[test]" --config-settings=cmake.define.cpc_DIR="$build"
cd "$root/python"
status=0
"$venv/bin/python" -m pytest -q tests "$@" || status=$?
if [ "$status" -eq 5 ]; then
  echo "python-test: pytest collected no test" >&2
fi
exit "$status"
