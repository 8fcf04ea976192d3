#!/usr/bin/env bash
# The docker image's runtime stage installs every library its binaries need: each shared
# library that a shipped binary names directly (readelf NEEDED) is resolved (ldd) to its file
# and then to its Debian package (dpkg -S), which must be in docker/runtime-packages.txt or in
# the debian:12 base image. And the Dockerfile installs that very list.
# Usage: docker_runtime_deps_test.sh REPO_ROOT BINARY...
set -euo pipefail
root=$1
shift
list=$root/docker/runtime-packages.txt
fail() { echo "FAIL: $*" >&2; exit 1; }
[[ -s $list ]] || fail "no $list"
grep -q 'runtime-packages.txt' "$root/docker/Dockerfile" || fail "the Dockerfile does not install $list"
# Present in every debian:12 image (essential, or needed by apt itself).
base="libc6 libgcc-s1 libstdc++6 zlib1g libzstd1 liblzma5 libbz2-1.0 libgcrypt20 libsystemd0"
listed=" $(grep -v '^#' "$list" | tr '\n' ' ') $base "
missing=""
for bin in "$@"; do
  [[ -x $bin ]] || fail "$bin is not an executable"
  deps=$(ldd "$bin")
  while read -r so; do
    [[ -n $so ]] || continue
    path=$(awk -v s="$so" '$1 == s { print $3 }' <<<"$deps")
    [[ -n $path && $path != "not" ]] || fail "$(basename "$bin"): $so is not found on this machine"
    pkg=$(dpkg -S "$(readlink -f "$path")" 2>/dev/null | head -n1 | cut -d: -f1 || true)
    [[ -n $pkg ]] || pkg=$(dpkg -S "$path" 2>/dev/null | head -n1 | cut -d: -f1 || true)
    [[ -n $pkg ]] || fail "$(basename "$bin"): no Debian package owns $path ($so)"
    if [[ $listed != *" $pkg "* ]]; then missing+="  $(basename "$bin") needs $so from $pkg"$'\n'; fi
  done < <(readelf -d "$bin" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
done
if [[ -n $missing ]]; then
  printf '%s' "$missing" >&2
  fail "add these packages to docker/runtime-packages.txt"
fi
echo "ok: every library of $# binaries is installed by the runtime stage"
