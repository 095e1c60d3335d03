#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The Debian packages (cpack -G DEB) from the build in ./build, then their checks: lintian with no
# errors, each package's contents, and the packages unpacked with dpkg-deb -x into a scratch
# root, where the consumer builds with find_package and with pkg-config and cpc-bake bakes the
# built-in mesh.  The .deb files stay in build/packages.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${CPC_BUILD_DIR:-$root/build}"
bash "$root/tools/setup.sh"
out="$build/packages"
rm -rf "$out"
if ! log="$(cd "$build" && cpack -G DEB -B "$out" 2>&1)"; then
  echo "$log" >&2
  exit 1
fi
rm -rf "$out/_CPack_Packages"
debs=("$out"/*.deb)
echo "package: built ${debs[*]##*/}"

lintian --fail-on error --tag-display-limit 0 "${debs[@]}"
echo "package: lintian reports no errors"

# What each package must hold, and what it must depend on or recommend.
# grep reading all it is given: grep -q would stop early and, under pipefail, fail the writer.
has() { grep -E "$1" >/dev/null; }
expect() {  # package, then patterns of paths it holds
  local deb=("$out/$1"_*.deb) pattern
  shift
  for pattern in "$@"; do
    dpkg-deb -c "${deb[0]}" | awk '{print $6}' | has "$pattern" ||
      { echo "package: ${deb[0]##*/} holds no $pattern" >&2; exit 1; }
  done
}
field() { dpkg-deb -f "$out/$1"_*.deb "$2"; }
expect libcpc0 '/libcpc\.so\.0$' 'README\.Debian$' '/copyright$'
expect libcpc-dev '/include/cpc\.h$' '/include/cpc_version\.h$' '/cmake/cpc/cpcConfig\.cmake$' '/pkgconfig/cpc\.pc$' \
  '/libcpc\.so$' '/abi/libcpc\.so\.0\.abi$'
expect cpc-tools '/bin/cpc-bake$' '/bin/cpc-analyze$' '/bin/cpc-bench$' '/bin/cpc-fit$' '/presets/marble\.json$' \
  '/man1/cpc-bake\.1\.gz$' '/man1/cpc-analyze\.1\.gz$' '/man1/cpc-bench\.1\.gz$' '/man1/cpc-fit\.1\.gz$'
for dep in libopenmesh libopenexr libpng ocl-icd-libopencl1; do
  field libcpc0 Depends | has "$dep" || { echo "package: libcpc0 does not depend on $dep" >&2; exit 1; }
done
field libcpc0 Recommends | has pocl-opencl-icd || { echo "package: libcpc0 does not recommend PoCL" >&2; exit 1; }
field cpc-tools Depends | has 'libcpc0 \(= ' || { echo "package: cpc-tools does not depend on libcpc0" >&2; exit 1; }
if compgen -G "$out/cpc-tools-mpi_*.deb" >/dev/null; then
  expect cpc-tools-mpi '/bin/cpc-bake-mpi$' '/man1/cpc-bake-mpi\.1\.gz$'
  field cpc-tools-mpi Depends | has libopenmpi || { echo "package: cpc-tools-mpi does not depend on Open MPI" >&2; exit 1; }
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for deb in "${debs[@]}"; do dpkg-deb -x "$deb" "$work/root"; done
usr="$work/root/usr"
libdir="$(dirname "$(find "$usr" -name libcpc.so.0)")"
bash "$root/tests/consumer/run.sh" "$build" "$root" "$usr"

# The unpacked tools, on the unpacked library (not the build's).
export LD_LIBRARY_PATH="$libdir"
linked="$(ldd "$usr/bin/cpc-bake")"
has "libcpc.so.0 => $libdir/" <<<"$linked" ||
  { echo "package: the unpacked cpc-bake does not load the unpacked libcpc:" >&2; echo "$linked" >&2; exit 1; }
for tool in "$usr"/bin/*; do
  version="$("$tool" --version)"
  [ "$version" = "$(basename "$tool") $(field libcpc0 Version)" ] ||
    { echo "package: $tool --version says '$version'" >&2; exit 1; }
done
(cd "$work" && CPC_CACHE_DIR=off "$usr/bin/cpc-bake" --builtin torus --quiet -o torus.ply)
[ -s "$work/torus.ply" ] || { echo "package: the unpacked cpc-bake wrote no PLY" >&2; exit 1; }
echo "package: the unpacked cpc-bake baked the built-in torus ($(stat -c %s "$work/torus.ply") bytes)"
