#!/usr/bin/env bash
# Fetches the Landsat 7 scene over Olinda (Brazil) and its DEM that Debian's r-cran-stars
# package ships, without installing R: apt-get download + dpkg -x, into .navmark/sample-data/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dest=$root/.navmark/sample-data
if [[ -f $dest/L7_ETMs.tif && -f $dest/olinda_dem_utm25s.tif ]]; then
  echo "sample data: present in $dest"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
chmod 755 "$work"
(cd "$work" && apt-get download r-cran-stars >/dev/null 2>&1) || {
  # apt-get download needs fresh package lists on a new machine.
  if [[ $(id -u) -eq 0 ]]; then apt-get update -qq; else sudo apt-get update -qq; fi
  (cd "$work" && apt-get download r-cran-stars >/dev/null)
}
dpkg -x "$work"/r-cran-stars_*.deb "$work/x"
mkdir -p "$dest"
src=$(dirname "$(find "$work/x" -name L7_ETMs.tif | head -n 1)")
for f in L7_ETMs.tif olinda_dem_utm25s.tif geomatrix.tif; do
  cp "$src/$f" "$dest/$f.tmp" && mv "$dest/$f.tmp" "$dest/$f"
done
echo "sample data: Landsat 7 scene and DEM of Olinda in $dest (from Debian's r-cran-stars)"
