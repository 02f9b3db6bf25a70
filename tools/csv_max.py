#!/usr/bin/env python3
"""The largest |COLUMN| of a flexarm-sim run CSV over T_FROM <= t < T_TO (stdlib only).

  /usr/bin/python3 tools/csv_max.py RUN.csv COLUMN T_FROM T_TO [COLUMN T_FROM T_TO ...]

Prints one line per window, `max |w_tip| on [15, 20) s: 0.0008651816812248638`; a window without
samples prints nan. Used by the docs check (tools/docs_check.py) for numbers the run's own
metrics line does not print, e.g. README's max |w(l)| on [15, 20] s of `make demo`.
"""
import csv
import math
import sys


def main(argv):
    if len(argv) < 5 or (len(argv) - 2) % 3:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 1
    with open(argv[1], newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    t_col = head.index("t")
    for k in range(2, len(argv), 3):
        col, a, b = argv[k], float(argv[k + 1]), float(argv[k + 2])
        if col not in head:
            print(f"csv_max: no column '{col}' in {argv[1]}", file=sys.stderr)
            return 1
        c = head.index(col)
        vals = [abs(float(r[c])) for r in rows[1:] if a <= float(r[t_col]) < b]
        print(f"max |{col}| on [{argv[k + 1]}, {argv[k + 2]}) s: {max(vals) if vals else math.nan!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
