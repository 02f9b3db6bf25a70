#!/usr/bin/env python3
"""Documented numbers stay true (ctest docs_check, label `docs`; `make docs-check`).

Re-runs the cheap commands that README.md and docs/*.md quote and compares the numbers printed
with the numbers quoted. Only explicitly marked examples are checked. A marker is an HTML comment
(invisible in rendered Markdown) in one of two forms.

1. Quoted output: a one-line marker right before a fenced code block (blank lines between are
   allowed). The block is an excerpt of the command's output:

       <!-- docs-check: ./build/flexarm-sim modes configs/sampled/smooth_1khz.yaml -->
       ```text
          1         72.68880031       11.568782         454.4921574       72.334673
       ```

   Every line of the block must be a line of the output, in order (lines in between may be
   left out; a line `...` is skipped): same text once every number is replaced by a
   placeholder, and each number equal to the printed one to the quoted number's digits.

2. Numbers in prose or a table: a multi-line marker with `expect:` before the paragraph (the
   lines up to the next blank line) that quotes them:

       <!-- docs-check
       cmd: ./build/flexarm-sim analyze configs/sampled/damped/smooth_1khz.yaml
       expect: "multiloop disk margin"=0.066 "worst at"=439 "delay tolerated"=43*1e-6
       unchecked: 0.82 s (wall clock)
       -->

   Each `expect` item is `[LABEL[#N]=]NUMBER[*SCALE]`: NUMBER must appear in the paragraph as
   written (so the marker cannot drift from the text) and, times SCALE, equal to its quoted
   digits the first (N-th) number after LABEL on an output line that contains LABEL (on any
   such line; without a label: any number of the output). Labels with spaces are quoted
   (shell-like); "delay tolerated"=43*1e-6 compares 43 (us, as the text says) with the printed
   seconds.

Keys of the multi-line form: `cmd:` (required), `expect:` (may repeat), `rtol:` a relative
tolerance for timing-free but platform-sensitive numbers (default 0: the quoted digits decide),
`timeout:` seconds (default 120), `unchecked:` free text naming quoted numbers that are
deliberately not checked (wall-clock times), printed with -v. The one-line form takes the
command only. Wall-clock times are never checked: a printed number next to the word `wall`
("0.216 s wall time", "wall 22.7 s") is skipped in a quoted block and is an error as an
`expect` match.

Comparison: a quoted number q with last digit at 10^e matches a printed number p when
|p - q| <= 10^e / 2 (or <= rtol |q|): 0.066 matches 0.06603, 439 matches 439.1, 1.38e-5
matches 1.38e-05; 0.0660 would not match 0.06603 + 0.0005.

Commands run with bash from the repository root (--root), with `./build/` and `build/` at the
start of a word replaced by --build (default: <root>/build), and with $T a fresh temporary
directory (write outputs there: `-o $T/run.csv`; "$T/" is removed from the output before it is
compared). A command that exits non-zero fails its example.

A mismatch prints FILE:LINE, the command, the quoted and the printed numbers; exit status 1.
`--self-test` runs the check on a temporary Markdown file with a deliberately wrong number and
asserts that it is caught (stdlib only, no build needed).
"""
import argparse
import decimal
import os
import pathlib
import re
import shlex
import subprocess
import sys
import tempfile
import time

# a number, not part of a word (smooth_1khz, e1, N_b) but possibly a factor (x0.95)
# (a lone '.' before it makes it part of another number, a range's '..' does not: x0.39..9.9)
BEFORE = r"(?<!\w)(?<!(?<!\.)\.)"
NUMBER = re.compile(BEFORE + r"x?([-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)(?![\w]|\.\d)")
WALL_BEFORE = re.compile(r"wall(?:[- ]clock)?(?: time)?\s*[:=]?\s*$", re.I)
WALL_AFTER = re.compile(r"^\s*(?:s|ms|us|min)?\s*(?:wall|of wall)", re.I)
MARKER_ONE = re.compile(r"^\s*<!--\s*docs-check:\s*(.*?)\s*-->\s*$")
MARKER_OPEN = re.compile(r"^\s*<!--\s*docs-check\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")
SLOW_S = 20.0


class Marker:
    def __init__(self, path, line):
        self.path, self.line = path, line
        self.cmd = None
        self.expect = []
        self.rtol = 0.0
        self.timeout = 120.0
        self.unchecked = []
        self.block = None        # [(line number, text)] of the quoted output block
        self.paragraph = None    # (first line number, text) of the quoting paragraph
        self.errors = []

    def where(self, line=None):
        return f"{self.path}:{self.line if line is None else line}"


def numbers(text):
    """[(value string, start, end)] of the numbers in a line."""
    return [(m.group(1), m.start(), m.end()) for m in NUMBER.finditer(text)]


def skeleton(text):
    return " ".join(NUMBER.sub("#", text).split())


def is_wall(text, start, end, prev_end, next_start):
    return bool(WALL_BEFORE.search(text[prev_end:start]) or WALL_AFTER.match(text[end:next_start]))


def matches(quoted, printed, rtol, scale=1.0):
    """True when the printed number equals the quoted one to its quoted digits (or rtol)."""
    try:
        q = decimal.Decimal(quoted.lstrip("+"))
        p = float(printed)
    except (decimal.InvalidOperation, ValueError):
        return False
    half_ulp = 0.5 * 10.0 ** q.as_tuple().exponent * scale
    qv = float(q) * scale
    return abs(p - qv) <= max(half_ulp * (1 + 1e-9), rtol * abs(qv))


def parse(path, root):
    """The markers of one Markdown file."""
    rel = path.relative_to(root) if path.is_relative_to(root) else path
    lines = path.read_text().splitlines()
    markers, i = [], 0
    while i < len(lines):
        m1, mo = MARKER_ONE.match(lines[i]), MARKER_OPEN.match(lines[i])
        if not (m1 or mo):
            i += 1
            continue
        mk = Marker(rel, i + 1)
        if m1:
            mk.cmd = m1.group(1)
            i += 1
        else:
            i += 1
            while i < len(lines) and lines[i].strip() != "-->":
                key, _, value = lines[i].strip().partition(":")
                value = value.strip()
                if key == "cmd":
                    mk.cmd = value
                elif key == "expect":
                    try:
                        mk.expect += shlex.split(value)
                    except ValueError as e:
                        mk.errors.append(f"bad expect line ({e})")
                elif key == "rtol":
                    mk.rtol = float(value)
                elif key == "timeout":
                    mk.timeout = float(value)
                elif key == "unchecked":
                    mk.unchecked.append(value)
                elif lines[i].strip():
                    mk.errors.append(f"unknown key '{key}' (cmd, expect, rtol, timeout, unchecked)")
                i += 1
            if i == len(lines):
                mk.errors.append("marker not closed by a line '-->'")
            i += 1
        if not mk.cmd:
            mk.errors.append("marker without a command")
        # what the marker refers to: skip blank lines and further markers
        j = i
        while j < len(lines):
            s = lines[j].strip()
            if not s:
                j += 1
            elif MARKER_ONE.match(lines[j]):
                j += 1
            elif MARKER_OPEN.match(lines[j]):
                while j < len(lines) and lines[j].strip() != "-->":
                    j += 1
                j += 1
            else:
                break
        if mk.expect:
            k = j
            while k < len(lines) and lines[k].strip():
                k += 1
            mk.paragraph = (j + 1, "\n".join(lines[j:k]))
        elif j < len(lines) and FENCE.match(lines[j]):
            fence = FENCE.match(lines[j]).group(1)
            k, block = j + 1, []
            while k < len(lines) and not lines[k].strip().startswith(fence):
                block.append((k + 1, lines[k].rstrip()))
                k += 1
            mk.block = block
        else:
            mk.errors.append("no `expect:` and no fenced code block after the marker")
        markers.append(mk)
    return markers


def run(mk, root, build):
    cmd = re.sub(r"(?<![\w./-])(?:\./)?build/", build.rstrip("/") + "/", mk.cmd)
    with tempfile.TemporaryDirectory(prefix="docs_check_") as tmp:
        env = dict(os.environ, T=tmp, MPLBACKEND="Agg")
        t0 = time.monotonic()
        try:
            p = subprocess.run(["bash", "-c", cmd], cwd=root, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, timeout=mk.timeout)
            out, rc = p.stdout, p.returncode
        except subprocess.TimeoutExpired as e:
            out = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            rc = f"timeout after {mk.timeout:g} s"
        secs = time.monotonic() - t0
        out = out.replace(tmp + "/", "")
    return out, rc, secs


def check_block(mk, out):
    problems = []
    outlines = out.splitlines()
    pos = 0
    for ln, q in mk.block:
        if not q.strip() or q.strip() in ("...", "…") or q.lstrip().startswith("$ "):
            continue
        sk, qn = skeleton(q), numbers(q)
        cands = [k for k in range(pos, len(outlines)) if skeleton(outlines[k]) == sk]
        if not cands:
            problems.append((ln, f"quoted line not in the output (from its line {pos + 1} on):\n"
                                 f"      quoted:  {q.strip()}"))
            continue
        best, best_bad = None, None
        for k in cands:
            pn = numbers(outlines[k])
            bad = []
            for idx, ((qv, _, _), (pv, ps, pe)) in enumerate(zip(qn, pn)):
                prev_end = pn[idx - 1][2] if idx else 0
                next_start = pn[idx + 1][1] if idx + 1 < len(pn) else len(outlines[k])
                if is_wall(outlines[k], ps, pe, prev_end, next_start):
                    continue
                if not matches(qv, pv, mk.rtol):
                    bad.append((qv, pv))
            if not bad:
                best, best_bad = k, []
                break
            if best is None:
                best, best_bad = k, bad
        if best_bad:
            pairs = ", ".join(f"{a} -> {b}" for a, b in best_bad)
            problems.append((ln, f"quoted -> printed: {pairs}\n      quoted:  {q.strip()}\n"
                                 f"      printed: {outlines[best].strip()}"))
        pos = best + 1
    return problems


def check_expect(mk, out):
    problems = []
    outlines = out.splitlines()
    first, text = mk.paragraph
    for item in mk.expect:
        label, _, value = item.rpartition("=")
        label, hash_, nth_s = label.rpartition("#") if re.search(r"#\d+$", label) else (label, "", "")
        nth = int(nth_s) if hash_ else 1
        value, _, scale_s = value.partition("*")
        try:
            scale = float(scale_s) if scale_s else 1.0
            decimal.Decimal(value)
        except (ValueError, decimal.InvalidOperation):
            problems.append((mk.line, f"expect item '{item}' is not [LABEL[#N]=]NUMBER[*SCALE]"))
            continue
        if not re.search(BEFORE + r"x?" + re.escape(value) + r"(?![\w]|\.\d)", text):
            problems.append((mk.line, f"expect {value}: not in the paragraph at line {first} "
                                      "(marker and text disagree)"))
            continue
        cands, walls = [], []
        for line in outlines:
            pn = numbers(line)
            if label:
                at = line.find(label)
                if at < 0:
                    continue
                after = [idx for idx, n in enumerate(pn) if n[1] >= at + len(label)]
                picks = after[nth - 1:nth]
            else:
                picks = range(len(pn))
            for idx in picks:
                pv, ps, pe = pn[idx]
                prev_end = pn[idx - 1][2] if idx else 0
                next_start = pn[idx + 1][1] if idx + 1 < len(pn) else len(line)
                (walls if is_wall(line, ps, pe, prev_end, next_start) else cands).append(pv)
        if any(matches(value, c, mk.rtol, scale) for c in cands):
            continue
        what = f"{label} " if label else ""
        if walls and not cands:
            problems.append((mk.line, f"expect {what}{value}: the printed {', '.join(walls)} is a "
                                      "wall-clock time (never checked: list it under unchecked:)"))
            continue
        qv = float(value) * scale

        def dist(c):
            return abs(float(c) - qv) / max(abs(qv), 1e-300)
        near = sorted(set(cands), key=dist)[:3]
        shown = f"{value}*{scale_s}" if scale_s else value
        problems.append((mk.line, f"quoted {what}{shown} -> printed "
                                  f"{', '.join(near) if near else '(no number' + (' after the label' if label else '') + ')'}"))
    return problems


def check_file(path, root, build, verbose, log):
    failures, summary = 0, []
    for mk in parse(path, root):
        if mk.errors:
            for e in mk.errors:
                log(f"{mk.where()}: docs-check marker: {e}")
            failures += 1
            continue
        out, rc, secs = run(mk, root, build)
        what = f"{len(mk.expect)} numbers" if mk.expect else f"{len(mk.block)}-line block"
        summary.append((mk, secs))
        if rc != 0:
            log(f"{mk.where()}: command failed ({rc}): {mk.cmd}\n" +
                "\n".join("      " + x for x in out.splitlines()[-15:]))
            failures += 1
            continue
        problems = check_expect(mk, out) if mk.expect else check_block(mk, out)
        slow = f" (slow: > {SLOW_S:g} s, do not mark)" if secs > SLOW_S else ""
        if problems:
            failures += 1
            for ln, msg in problems:
                log(f"{mk.where(ln)}: MISMATCH, command: {mk.cmd}\n  {msg}")
        if verbose or problems or slow:
            state = "FAILED" if problems else "ok"
            log(f"{mk.where()}: {state}, {what}, {secs:.2f} s{slow}: {mk.cmd}")
            for u in mk.unchecked:
                log(f"      not checked: {u}")
    return failures, summary


def default_files(root):
    return [root / "README.md"] + sorted((root / "docs").glob("*.md"))


def self_test():
    """The check must be able to fail: a wrong quoted number is reported, right ones pass."""
    doc = (
        "# t\n\n"
        "<!-- docs-check: echo 'metrics: ATEM e1 0.01514, MIM tau 12.403 N m (0.216 s wall time)' -->\n"
        "```text\n"
        "metrics: ATEM e1 0.0151, MIM tau 12.4 N m (9.9 s wall time)\n"
        "```\n\n"
        "<!-- docs-check: printf 'mode 1 72.68880031\\nmode 2 717.952796\\n' -->\n"
        "```\n"
        "mode 1 72.7\n"
        "mode 2 718.9\n"
        "```\n\n"
        "<!-- docs-check\n"
        "cmd: echo 'multiloop disk margin 0.06603 (worst at 439.1 Hz); delay 4.309e-05 s; wall 0.8 s'\n"
        "expect: \"disk margin\"=0.066 \"worst at\"=439 \"delay\"=43*1e-6 0.09\n"
        "unchecked: 0.8 s (wall clock)\n"
        "-->\n"
        "Its margin is 0.066 at 439 Hz, 43 us, wrongly 0.09, in 0.8 s.\n"
    )
    logged = []
    with tempfile.TemporaryDirectory() as d:
        root = pathlib.Path(d)
        (root / "doc.md").write_text(doc)
        failures, summary = check_file(root / "doc.md", root, str(root / "build"), False, logged.append)
    text = "\n".join(logged)
    ok = (failures == 2 and len(summary) == 3
          and "doc.md:11: MISMATCH" in text and "718.9 -> 717.952796" in text   # block: wrong digit
          and "doc.md:14: MISMATCH" in text and "quoted 0.09 -> printed 0.06603" in text  # prose
          and "doc.md:5:" not in text and "doc.md:10:" not in text           # wall time, right digits
          and not any(f"quoted {k}" in text for k in ("disk margin", "worst at", "delay")))
    print("self-test:", "ok" if ok else f"FAILED (failures {failures}):\n{text}")
    return 0 if ok else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", type=pathlib.Path, help="Markdown files (default: README.md docs/*.md)")
    ap.add_argument("--root", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parent.parent)
    ap.add_argument("--build", help="build directory the commands' ./build/ stands for (default: ROOT/build)")
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per example, with its run time")
    ap.add_argument("--self-test", action="store_true")
    a = ap.parse_args()
    if a.self_test:
        return self_test()
    root = a.root.resolve()
    build = str(pathlib.Path(a.build).resolve()) if a.build else str(root / "build")
    files = [f.resolve() for f in a.files] or default_files(root)
    failures, summary, t0 = 0, [], time.monotonic()
    for f in files:
        n, s = check_file(f, root, build, a.verbose, lambda m: print(m, flush=True))
        failures += n
        summary += s
    print(f"docs check: {len(summary)} examples in {len({m.path for m, _ in summary})} files, "
          f"{failures} failed, {time.monotonic() - t0:.1f} s")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
