#!/usr/bin/env bash
# Docs that do not rot: in README.md and docs/*.md,
#   - every relative link names a file that exists, and its #anchor a heading of that file;
#   - every `navmark COMMAND ...` or `navmark-onboard COMMAND ...` line of a fenced sh block
#     (with its continuation lines) uses only flags that the command's --help lists, so a
#     renamed or removed flag fails here, not on a user.
# Usage: docs_test.sh SOURCE_DIR NAVMARK NAVMARK_ONBOARD
set -euo pipefail
src=$1 navmark=$2 onboard=$3
python3 - "$src" "$navmark" "$onboard" <<'PY'
import glob, os, re, subprocess, sys
src, navmark, onboard = sys.argv[1:]
files = [os.path.join(src, "README.md")] + sorted(glob.glob(os.path.join(src, "docs", "*.md")))
failures = []

def slug(heading):
    # GitHub's anchors: lower case, punctuation dropped (but - and _), spaces to hyphens.
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")

def headings(path):
    out, code = set(), False
    for line in open(path, encoding="utf-8"):
        if line.startswith("```"):
            code = not code
        elif not code and line.startswith("#"):
            out.add(slug(line.lstrip("#")))
    return out

help_cache = {}
def help_of(binary, words):
    key = (binary, tuple(words))
    if key not in help_cache:
        r = subprocess.run([binary, *words, "--help"], capture_output=True, text=True)
        help_cache[key] = r.stdout if r.returncode == 0 else None
    return help_cache[key]

checked_links = checked_flags = 0
for path in files:
    text = open(path, encoding="utf-8").read()
    rel = os.path.relpath(path, src)
    # Links outside code.
    prose = re.sub(r"```.*?```", "", text, flags=re.S)
    for target in re.findall(r"\]\(([^)\s]+)\)", prose):
        if re.match(r"^[a-z]+://", target) or target.startswith("mailto:"):
            continue
        file, _, anchor = target.partition("#")
        dest = os.path.normpath(os.path.join(os.path.dirname(path), file)) if file else path
        checked_links += 1
        if not os.path.exists(dest):
            failures.append(f"{rel}: link to {target}: {os.path.relpath(dest, src)} does not exist")
        elif anchor and dest.endswith(".md") and anchor not in headings(dest):
            failures.append(f"{rel}: link to {target}: no heading '{anchor}' in {os.path.relpath(dest, src)}")
    # Commands in fenced sh blocks.
    for block in re.findall(r"```sh[^\n]*\n(.*?)```", text, flags=re.S):
        lines, joined = block.split("\n"), []
        for line in lines:
            if joined and joined[-1].endswith("\\"):
                joined[-1] = joined[-1][:-1] + " " + line.strip()
            else:
                joined.append(line)
        for line in joined:
            code = line.split("#")[0]
            m = re.match(r"^\s*(?:\$ )?(navmark|navmark-onboard)\s+([a-z][a-z-]*)((?:\s+[a-z][a-z-]*)?)", code)
            if not m:
                continue
            binary = navmark if m.group(1) == "navmark" else onboard
            words = [m.group(2)]
            sub = m.group(3).strip()
            top = help_of(binary, words) or ""
            if sub and "Subcommands" in top and re.search(r"^\s+" + sub + r"\b", top, re.M):
                words.append(sub)
            h = help_of(binary, words)
            if h is None:
                failures.append(f"{rel}: `{m.group(1)} {' '.join(words)}` has no --help (no such command?)")
                continue
            for flag in re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", code):
                checked_flags += 1
                if not re.search(r"(^|[\s,])" + re.escape(flag) + r"(?![\w-])", h):
                    failures.append(f"{rel}: `{m.group(1)} {' '.join(words)} {flag}`: not in its --help")
for f in failures:
    print("FAILED:", f)
print(f"{checked_links} links and {checked_flags} flags checked in {len(files)} files, {len(failures)} failures")
sys.exit(1 if failures else 0)
PY
