#!/usr/bin/env bash
# The experiment scripts' shared option parsing (scripts/experiment_lib.sh): matrix_options
# fills each kind of option (a value, its words, a (--flag value) array, an absolute path) and
# the images, and refuses an unknown option, a missing value and too few or too many images;
# experiment_options names its positional paths and leaves the rest; image_years reads the
# years from the file names and refuses two images of one year.
# Usage: experiment_options_test.sh SOURCE_DIR BIN_DIR
set -uo pipefail
src=$(realpath "$1") bin=$(realpath "$2")
work=$(mktemp -d /tmp/navmark-options-XXXXXX)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
failed=0
check() {  # check NAME EXPECTED ACTUAL
  if [[ $2 == "$3" ]]; then echo "ok - $1"; else echo "FAILED: $1: expected '$2', got '$3'"; failed=1; fi
}
# A script of the experiments' shape: its header is its usage.
cat >matrix.sh <<SH
#!/usr/bin/env bash
# A matrix for the test.
# Usage: matrix.sh IMAGE IMAGE [...]
set -euo pipefail
source "$src/scripts/experiment_lib.sh"
terrain=(--terrain-height 0) kinds="brisk" locate_flags=() band=() caches= out=default
matrix_options 2 3 "--terrain-height:+terrain --kinds:kinds --locate:@locate_flags --band:+band
  --caches:/caches --out:out" "\$@"
image_years
echo "terrain=\${terrain[*]}|kinds=\$kinds|locate=\${#locate_flags[@]}:\${locate_flags[*]}|band=\${band[*]}|caches=\$caches|out=\$out"
echo "images=\${images[*]}|years=\${years[*]}|2014=\${image_of[2014]}"
SH
cat >experiment.sh <<SH
#!/usr/bin/env bash
# An experiment for the test.
set -euo pipefail
source "$src/scripts/experiment_lib.sh"
experiment_options "db_image flight_image" "\$@"
echo "db=\$db_image|flight=\$flight_image|rest=\${rest[*]}|terrain=\${terrain[*]}|ingest=\${ingest_flags[*]}"
SH
chmod +x matrix.sh experiment.sh
mkdir -p caches
export NAVMARK_BIN=$bin
got=$(./matrix.sh a_20120731.tif b_20140720.tif --terrain-height 480 --kinds "brisk template" \
  --locate "--six-dof --template-channels orientation" --band 4 --caches caches --out o 2>&1)
check "every kind of option" \
  "terrain=--terrain-height 480|kinds=brisk template|locate=3:--six-dof --template-channels orientation|band=--band 4|caches=$work/caches|out=o
images=$work/a_20120731.tif $work/b_20140720.tif|years=2012 2014|2014=$work/b_20140720.tif" "$got"
got=$(./matrix.sh a_20120731.tif b_20140720.tif 2>&1 | head -n 1)
check "the defaults stand" "terrain=--terrain-height 0|kinds=brisk|locate=0:|band=|caches=|out=default" "$got"
got=$(./matrix.sh a.tif b.tif --bogus 1 2>&1); rc=$?
check "an unknown option is refused" "2 unknown option --bogus (see --help)" "$rc $got"
got=$(./matrix.sh a.tif b.tif --kinds 2>&1); rc=$?
check "a missing value is refused" "2 --kinds needs a value (see --help)" "$rc $got"
got=$(./matrix.sh a.tif 2>&1); rc=$?
check "too few images print the usage" "2 # A matrix for the test." "$rc $(head -n 1 <<<"$got")"
got=$(./matrix.sh a.tif b.tif c.tif d.tif 2>&1); rc=$?
check "too many images print the usage" "2 # Usage: matrix.sh IMAGE IMAGE [...]" "$rc $(tail -n 1 <<<"$got")"
got=$(./matrix.sh --help 2>&1); rc=$?
check "--help prints the header" "0 2" "$rc $(wc -l <<<"$got")"
got=$(./matrix.sh x_20120731.tif y_20120801.tif 2>&1); rc=$?
check "two images of one year are refused" "2 two images of 2012" "$rc $got"
got=$(./experiment.sh db.tif fl.tif outdir --ingest "--detector-threshold 10" --terrain-height 5 2>&1)
check "experiment_options names its paths and leaves the rest" \
  "db=$work/db.tif|flight=$work/fl.tif|rest=outdir|terrain=--terrain-height 5|ingest=--detector-threshold 10" "$got"
got=$(./experiment.sh db.tif 2>&1); rc=$?
check "too few paths print the usage" "2 # An experiment for the test." "$rc $got"
exit $failed
