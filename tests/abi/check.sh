#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Compares the built library's ABI with the baseline kept in the repository.
# Any reported change fails: if the change is intended, regenerate the baseline
# (README, "ABI") and commit it with the change.  Usage: check.sh LIBRARY SOURCE_DIR
set -euo pipefail
lib="$1"
dir="$2/tests/abi"
if abidiff --suppressions "$dir/public.suppr" "$dir/libcpc.so.0.abi" "$lib"; then
  echo "ABI unchanged against tests/abi/libcpc.so.0.abi"
else
  status=$?
  echo "ABI differs from tests/abi/libcpc.so.0.abi (abidiff status $status). If intended:" >&2
  echo "  abidw --exported-interfaces-only --no-corpus-path build/libcpc.so > tests/abi/libcpc.so.0.abi" >&2
  exit 1
fi
