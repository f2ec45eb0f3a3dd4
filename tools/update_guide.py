#!/usr/bin/env python3
"""Refreshes the outputs shown in docs/guide.md after a change of numbers.

Runs every `$ post-opt ...` line of the guide's console blocks in order (as
tests/docs_guide.rs does, from a scratch directory that sees problems/ and
docs/), and replaces each shown output line that the command no longer
prints by the printed line of the same shape (same words, numbers masked);
a line with `…` is a prefix, kept as one.
Lines that find no such partner are reported, not changed. Needs
`cargo build --release` first.

    python3 tools/update_guide.py
"""
import os, pathlib, re, shlex, subprocess, sys, tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "post-opt"
GUIDE = ROOT / "docs" / "guide.md"
NUM = re.compile(r"[-+]?\d[\d.,]*(e[-+]?\d+)?")


def shape(line):
    return NUM.sub("#", line).split()


def run(cmd, scratch):
    cmd = cmd.split("  # exit ")[0].strip()
    stdin = None
    if " < " in cmd:
        cmd, f = cmd.split(" < ", 1)
        stdin = open(os.path.join(scratch, f.strip()))
    words = shlex.split(cmd)
    out = subprocess.run([str(BIN)] + words[1:], cwd=scratch, stdin=stdin,
                         capture_output=True, text=True)
    return [l.rstrip() for l in (out.stdout + out.stderr).splitlines()]


def main():
    lines = GUIDE.read_text().split("\n")
    scratch = tempfile.mkdtemp(prefix="post-opt-guide-")
    for d in ("problems", "docs"):
        os.symlink(ROOT / d, os.path.join(scratch, d))
    fence, actual, used, changed = None, None, set(), 0
    for i, line in enumerate(lines):
        if fence is None:
            if line.startswith("```"):
                fence = line[3:].strip()
            continue
        if line.rstrip() == "```":
            fence = None
            continue
        if fence != "console":
            continue
        if line.startswith("$ "):
            actual, used = run(line[2:], scratch), set()
            continue
        want = line.rstrip()
        if actual is None or want == "...":
            continue
        # A line with "…" shows a prefix of the printed line.
        pre, ell, post = want.partition("…")
        cut = len(pre) if ell else None
        if (ell and any(a.startswith(pre) for a in actual)) or want in actual:
            continue
        partner = next((k for k, a in enumerate(actual)
                        if k not in used and a not in lines
                        and shape(a[:cut]) == shape(pre if ell else want)), None)
        if partner is None:
            print(f"guide line {i + 1}: no printed line like\n  {want}", file=sys.stderr)
            continue
        used.add(partner)
        lines[i] = actual[partner][:cut] + ell + post if ell else actual[partner]
        changed += 1
    GUIDE.write_text("\n".join(lines))
    print(f"{changed} lines updated")


main()
