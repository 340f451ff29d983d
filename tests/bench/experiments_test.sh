#!/usr/bin/env bash
# bench/experiments.sh takes hours, so the tests check its plan: a dry run lists every command
# (the root-only ones too) and runs none, and each command names a script that exists or a
# zerocast-bench subcommand that exists and takes the flags given.
set -euo pipefail
src=$1 build=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$src/bench/experiments.sh" --dry-run "$build" "$work/out" > "$work/plan.txt"
[ ! -e "$work/out" ]  # nothing made
grep -q "dry run: nothing was run" "$work/plan.txt"
python3 - "$work/plan.txt" "$build/bench/zerocast-bench" <<'PY'
import os, shlex, subprocess, sys
plan, bench = sys.argv[1], sys.argv[2]
commands = [l[2:].rsplit(" > ", 1)[0] for l in open(plan) if l.startswith("$ ")]
assert len(commands) > 40, len(commands)
scripts = bench_runs = 0
for c in commands:
    words = shlex.split(c)
    program = words[0]
    assert os.access(program, os.X_OK), program
    if program.endswith(".sh"):
        scripts += 1
    elif program == bench:
        bench_runs += 1
        sub = words[1]
        help_text = subprocess.run([bench, sub, "--help"], capture_output=True, text=True, check=True).stdout
        for w in words[2:]:
            if w.startswith("--"):
                assert w in help_text, f"zerocast-bench {sub} has no {w}"
assert scripts >= 10 and bench_runs >= 10, (scripts, bench_runs)
print(f"experiments.sh plan: {len(commands)} commands, {scripts} script runs, {bench_runs} zerocast-bench runs, every flag known")
PY
if "$src/bench/experiments.sh" 2> "$work/err.txt"; then echo "no BUILD accepted" >&2; exit 1; fi
grep -q "usage:" "$work/err.txt"
