#!/usr/bin/env bash
# Docs that do not rot, run: every fenced block marked ```sh runnable in README.md and then
# docs/*.md (in that order, in one shell, so a later page may go on from the README's tour) is
# run in a throw-away folder that looks like a checkout (build/bin and .navmark/sample-data
# linked to the real ones), with `set -e`. A block fails the test when it exits non-zero or
# when its output lacks the line its marker expects (```sh runnable expect="TEXT").
# Loopback port 50551 in the docs is replaced by a free port, so that parallel tests do not meet.
# Usage: docs_run_test.sh SOURCE_DIR BIN_DIR SAMPLE_DATA_DIR
set -uo pipefail
src=$1 bin=$2 data=$3
[[ -f $data/L7_ETMs.tif ]] || { echo "FAILED: sample data missing in $data: run scripts/fetch-sample-data.sh"; exit 1; }
work=$(mktemp -d /tmp/navmark-docs-run-XXXXXX)
chmod 755 "$work"
mkdir -p "$work/build" "$work/.navmark"
ln -s "$(realpath "$bin")" "$work/build/bin"
ln -s "$(realpath "$data")" "$work/.navmark/sample-data"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
keep=${NAVMARK_E2E_KEEP:-}

# The blocks, as one script that marks where each starts and ends.
python3 - "$src" "$port" "$work/blocks.sh" "$work/expect.txt" <<'PY'
import glob, os, re, sys
src, port, script, expect = sys.argv[1:]
files = [os.path.join(src, "README.md")] + sorted(glob.glob(os.path.join(src, "docs", "*.md")))
out, exp, n = [], [], 0
for path in files:
    text = open(path, encoding="utf-8").read()
    for m in re.finditer(r"^```sh runnable([^\n]*)\n(.*?)^```", text, flags=re.S | re.M):
        n += 1
        e = re.search(r'expect="([^"]*)"', m.group(1))
        rel = os.path.relpath(path, src)
        line = text[:m.start()].count("\n") + 1
        exp.append(f"{n}\t{rel}:{line}\t{e.group(1) if e else ''}")
        out.append(f"echo '::block {n}'\n{m.group(2).replace('50551', port)}\necho '::end {n}'\n")
open(script, "w").write("".join(out))
open(expect, "w").write("\n".join(exp) + "\n")
print(f"{n} runnable blocks")
PY
blocks=$(grep -c . "$work/expect.txt")
[[ $blocks -ge 2 ]] || { echo "FAILED: fewer than 2 runnable blocks found in the docs"; exit 1; }

(
  cd "$work"
  cleanup() {
    for p in $(jobs -p); do kill "$p" 2>/dev/null; done
    wait 2>/dev/null
    [[ -n ${NAVMARK_HOME:-} ]] && "$work/build/bin/navmark" db stop >/dev/null 2>&1
    true
  }
  trap cleanup EXIT
  set -e
  source ./blocks.sh
) >"$work/out.log" 2>&1
rc=$?

fail=0
while IFS=$'\t' read -r n where want; do
  if ! grep -q "^::end $n\$" "$work/out.log"; then
    if grep -q "^::block $n\$" "$work/out.log"; then
      echo "FAILED: the block at $where exited $rc; its output:"
      sed -n "/^::block $n\$/,\$p" "$work/out.log" | tail -n 40
    else
      echo "FAILED: the block at $where did not run (an earlier one failed)"
    fi
    fail=1
    continue
  fi
  if [[ -n $want ]] && ! sed -n "/^::block $n\$/,/^::end $n\$/p" "$work/out.log" | grep -qF -- "$want"; then
    echo "FAILED: the block at $where ran, but its output lacks \"$want\":"
    sed -n "/^::block $n\$/,/^::end $n\$/p" "$work/out.log" | tail -n 20
    fail=1
  else
    echo "ok: the block at $where${want:+ (\"$want\")}"
  fi
done <"$work/expect.txt"
if [[ -n $keep ]]; then echo "kept $work"; else rm -rf "$work"; fi
exit $fail
