#!/usr/bin/env python3
"""The layer rule of docs/architecture.md, checked over include/flexarm/ and src/ (ctest: layer_rule).

Each folder of include/flexarm/ is a layer; a header may include flexarm headers only of the
layers listed for its own below. The real-time layers (model, operators, beam, sensors,
observer, control) never include plant/, loop/, io/ or identify/: a controller built into a
control computer must not drag in the simulated plant or the YAML loader. A source file of
src/ has the layer of its folder (src/<layer>/; src/io/config/ is io's loader) or else of its own
header (its first flexarm include) and obeys the same table.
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


def violations(path: pathlib.Path, layer: str, what: str) -> list:
    """The flexarm includes of one file that its layer may not make, one line each."""
    found = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        m = INCLUDE.match(line)
        if not m:
            continue
        target, name = m.group(1), m.group(2)
        if target in ALLOWED[layer] or f"{target}/{name}" in ALLOWED[layer]:
            continue
        kind = "real-time " if layer in REALTIME else ""
        found.append(f"{path}:{n}: {kind}layer '{layer}'{what} includes flexarm/{target}/{name}")
    return found


def check(root: pathlib.Path) -> list:
    problems = []
    base = root / "include" / "flexarm"
    for header in sorted(base.rglob("*.hpp")):
        layer = header.relative_to(base).parts[0]
        if layer not in ALLOWED:
            problems.append(f"{header}: folder '{layer}' is not a layer of docs/architecture.md")
            continue
        problems += violations(header, layer, "")
    problems += check_sources(root)
    return problems


def source_layer(root: pathlib.Path, source: pathlib.Path):
    """The layer of a src/ file: the folder it is in (src/<layer>/...); None outside one."""
    rel = source.relative_to(root / "src").parts
    return rel[0] if len(rel) > 1 and rel[0] in ALLOWED else None


def check_sources(root: pathlib.Path) -> list:
    """The same rule for src/: a source file includes only what its layer may (private headers
    of src/ itself are not flexarm/ includes and are not checked)."""
    problems = []
    src = root / "src"
    if not src.is_dir():
        return problems
    for source in sorted(list(src.rglob("*.cpp")) + list(src.rglob("*.hpp"))):
        layer = source_layer(root, source)
        if layer is None:
            problems.append(f"{source}: not in a layer folder (src/<layer>/ mirrors include/flexarm/)")
            continue
        problems += violations(source, layer, " (source)")
    return problems


def self_test() -> int:
    """The check must be able to fail: a control/ header that includes plant/ is reported."""
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        bad = pathlib.Path(d) / "include" / "flexarm" / "control"
        bad.mkdir(parents=True)
        (bad / "bad.hpp").write_text('#pragma once\n#include "flexarm/plant/plant.hpp"\n#include "flexarm/beam/beam_dynamics.hpp"\n')
        src = pathlib.Path(d) / "src" / "sensors"
        src.mkdir(parents=True)
        (src / "bad.cpp").write_text('#include "flexarm/sensors/analog_filter.hpp"\n#include "flexarm/loop/assembly.hpp"\n')
        (src.parent / "flat.cpp").write_text('#include "flexarm/sensors/analog_filter.hpp"\n')
        found = check(pathlib.Path(d))
    ok = (len(found) == 3 and "bad.hpp:2: real-time layer 'control' includes flexarm/plant/plant.hpp" in found[0] and
          "flat.cpp: not in a layer folder" in found[1] and
          "bad.cpp:2: real-time layer 'sensors' (source) includes flexarm/loop/assembly.hpp" in found[2])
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
    sources = len(list((root / "src").rglob("*.cpp"))) if (root / "src").is_dir() else 0
    print(f"layer rule: {headers} headers, {sources} sources, {len(problems)} violations")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
