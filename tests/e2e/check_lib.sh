# Sourced by the end-to-end scripts (not run):
#   check "what" command...   runs the command; counts it in `pass` or `fail`, naming a failure
#   sample_data DIR           sets `tif` and `dem` to Debian's Olinda scene in DIR, or fails
#                             saying how to fetch it
pass=0
fail=0
check() {
  local what=$1
  shift
  if "$@"; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAILED: $what"; fi
}
sample_data() {
  tif=$1/L7_ETMs.tif
  dem=$1/olinda_dem_utm25s.tif
  if [[ ! -f $tif || ! -f $dem ]]; then
    echo "FAILED: sample data missing in $1: run scripts/fetch-sample-data.sh"
    echo "0 passed, 1 failed"
    exit 1
  fi
}
