#!/usr/bin/env bash
# Installs every package NavMark needs on Debian 12 (idempotent: skips apt when all are present).
# Why each is here:
#   build-essential cmake ninja-build pkg-config git clang-format   build and format
#   ccache                   compiler cache: a rebuild, another build folder or a fresh clone
#                            on the same machine reuses what was compiled (scripts/build.sh)
#   clang-14 libclang-rt-14-dev   libFuzzer and its sanitizers (scripts/fuzz.sh)
#   libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler   the wire (gRPC, Protobuf)
#   libpq-dev postgresql-15 postgresql-15-postgis-3 postgresql-client-15   the store and its embedded cluster
#   libopencv-dev            keypoints and descriptors (BRISK, ORB, AKAZE, SIFT)
#   libeigen3-dev libceres-dev   geometry and least squares (fine tracking, calibration)
#   libgeographiclib-dev     geodesy (ECEF, NED, geodesics, UTM convergence)
#   libgdal-dev gdal-bin libproj-dev proj-data proj-bin   rasters, CRSs, the EGM96 geoid grid
#   libflann-dev             nearest-neighbour search (wide-area search baseline)
#   libfaiss-dev             FAISS's binary IVF, one of the indexes bench_search_index compares
#   libssl-dev               SHA-256 for migration checksums and source fingerprints
#   libxxhash-dev            XXH3 checksums of onboard cache entries (a 1.2 MB tile in ~0.05 ms)
#   libpng-dev               frames read on board without OpenCV's codecs (which bring GDAL along)
#   libcli11-dev             command-line parsing with --help
#   nlohmann-json3-dev       JSON for settings records and structured logs
#   libgtest-dev libgmock-dev libbenchmark-dev   tests and benchmarks
#   dpkg-dev                 apt-get download / dpkg -x for the sample data (scripts/fetch-sample-data.sh)
#   openssl                  the TLS test makes its own certificates
#   python3                  the end-to-end tests' checks (links and flags of the docs, JSON)
#   patroni etcd-server      the highly available store: Patroni manages a primary and its
#                            standbys, etcd holds the leader key (`navmark db start --ha 3`,
#                            the failover test)
#   gpsd                     the live mode's test: gpsd reads fly's NMEA stream (its client,
#                            gpspipe, is taken from gpsd-clients' package alone, without the 60
#                            GUI and plotting packages that gpsd-clients depends on)
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git clang-format ccache clang-14 libclang-rt-14-dev
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libpq-dev postgresql-15 postgresql-15-postgis-3 postgresql-client-15
  libopencv-dev libeigen3-dev libceres-dev libgeographiclib-dev
  libgdal-dev gdal-bin libproj-dev proj-data proj-bin libflann-dev libfaiss-dev
  libssl-dev libcli11-dev nlohmann-json3-dev libxxhash-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev dpkg-dev openssl python3 gpsd patroni python3-etcd etcd-server
)
# gpspipe (gpsd-clients' C client, which needs only libgps) into .navmark/tools/: apt-get
# download + dpkg -x, as the sample data is fetched.
gpspipe_tool() {
  local dest=$root/.navmark/tools
  [[ -x $dest/gpspipe ]] && return 0
  local work
  work=$(mktemp -d)
  (cd "$work" && apt-get download gpsd-clients >/dev/null 2>&1) || {
    "${sudo[@]}" apt-get update -qq
    (cd "$work" && apt-get download gpsd-clients >/dev/null)
  }
  dpkg -x "$work"/gpsd-clients_*.deb "$work/x"
  mkdir -p "$dest"
  cp "$work/x/usr/bin/gpspipe" "$dest/gpspipe.tmp" && mv "$dest/gpspipe.tmp" "$dest/gpspipe"
  rm -rf "$work"
  echo "setup: gpspipe in $dest (from Debian's gpsd-clients)"
}
root=$(cd "$(dirname "$0")/.." && pwd)
sudo=()
if [[ $(id -u) -ne 0 ]] && command -v sudo >/dev/null; then sudo=(sudo); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "setup: all ${#packages[@]} packages present"
  gpspipe_tool
  exit 0
fi
if [[ $(id -u) -ne 0 && ${#sudo[@]} -eq 0 ]]; then
  echo "setup: need root (or sudo) to install: ${missing[*]}" >&2
  exit 1
fi
echo "setup: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
# Debian's server package starts a default cluster on port 5432; NavMark does not use it
# (it runs its own cluster on a private socket) and leaves it alone.
gpspipe_tool
echo "setup: done"
