#!/usr/bin/env python3
"""The layer rule of docs/architecture.md, checked over include/flexarm/ (ctest: layer_rule).

Each folder of include/flexarm/ is a layer; a header may include flexarm headers only of the
layers listed for its own below. The real-time layers (model, operators, beam, sensors,
observer, control) never include plant/, loop/, io/ or identify/: a controller built into a
control computer must not drag in the simulated plant or the YAML loader.
Exit status 0 when the rule holds, 1 with one line per violation (file:line: what) otherwise.
"""
import pathlib
import re
import sys

REALTIME = {"numerics", "model", "operators", "beam", "sensors", "observer", "control"}
ALLOWED = {
    "numerics": {"numerics"},
    "model": {"numerics", "model"},
    "operators": {"numerics", "operators"},
    "beam": {"numerics", "model", "operators", "beam"},
    "sensors": {"numerics", "model", "operators", "beam", "sensors"},
    "observer": {"numerics", "model", "operators", "beam", "sensors", "observer"},
    "control": {"numerics", "model", "operators", "beam", "sensors", "observer", "control"},
    "plant": {"numerics", "model", "operators", "beam", "plant"},
    # loop/ may read open-loop input tables (io/input_table.hpp has no flexarm dependency)
    "loop": {"numerics", "model", "operators", "beam", "sensors", "observer", "control", "plant", "loop", "io/input_table.hpp"},
    "io": {"numerics", "model", "operators", "beam", "sensors", "observer", "control", "plant", "loop", "io"},
    "identify": {"numerics", "model", "operators", "beam", "sensors", "observer", "control", "plant", "loop", "io", "identify"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s*"flexarm/([a-z_]+)/([A-Za-z0-9_.]+)"')


def check(root: pathlib.Path) -> list:
    problems = []
    base = root / "include" / "flexarm"
    for header in sorted(base.rglob("*.hpp")):
        layer = header.relative_to(base).parts[0]
        if layer not in ALLOWED:
            problems.append(f"{header}: folder '{layer}' is not a layer of docs/architecture.md")
            continue
        for n, line in enumerate(header.read_text().splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target, name = m.group(1), m.group(2)
            if target in ALLOWED[layer] or f"{target}/{name}" in ALLOWED[layer]:
                continue
            kind = "real-time " if layer in REALTIME else ""
            problems.append(f"{header}:{n}: {kind}layer '{layer}' includes flexarm/{target}/{name}")
    return problems


def self_test() -> int:
    """The check must be able to fail: a control/ header that includes plant/ is reported."""
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        bad = pathlib.Path(d) / "include" / "flexarm" / "control"
        bad.mkdir(parents=True)
        (bad / "bad.hpp").write_text('#pragma once\n#include "flexarm/plant/plant.hpp"\n#include "flexarm/beam/beam_dynamics.hpp"\n')
        found = check(pathlib.Path(d))
    ok = len(found) == 1 and "bad.hpp:2: real-time layer 'control' includes flexarm/plant/plant.hpp" in found[0]
    print("self-test:", "ok" if ok else f"FAILED ({found})")
    return 0 if ok else 1


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == "--self-test":
        return self_test()
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent)
    problems = check(root)
    for p in problems:
        print(p)
    headers = len(list((root / "include" / "flexarm").rglob("*.hpp")))
    print(f"layer rule: {headers} headers, {len(problems)} violations")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
