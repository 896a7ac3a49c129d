#!/usr/bin/env python3
"""Fails when a module includes one docs/architecture.md does not let it use.

The page's modules table (the one whose header is `| module | may use | target | ...`) is the
rule: each module (a folder of include/binpick/ and src/) may include its own headers, the
top-level ones (binpick/error.hpp, types.hpp, ...) and those of the modules its `may use`
cell lists. The check also fails when a folder is missing from the table, or the table names
a module with no folder, or src/CMakeLists.txt builds a module's sources into another target
than the table's. Usage: layering.py SOURCE_DIR
"""
import pathlib
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def read_table(page):
    rows, in_table = {}, False
    for line in page.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| module | may use | target"):
            in_table = True
            continue
        if in_table and not line.startswith("|"):
            break
        if in_table and not set(cells[0]) <= set("-: "):
            module = cells[0].strip("`")
            uses = {u.strip().strip("`") for u in cells[1].split(",") if u.strip() not in ("", "-")}
            rows[module] = (uses, cells[2].strip("`"))
    if not rows:
        sys.exit(f"{page}: no modules table (a header '| module | may use | target | ...')")
    return rows


def module_of(include, own, folders):
    """The module an include names, or None for a top-level header or a library's."""
    parts = include.split("/")
    if parts[0] == "binpick":
        return parts[1] if len(parts) > 2 else None
    if len(parts) > 1 and parts[0] in folders:  # src-relative: "internal/json.hpp", "../io/x.hpp"
        return parts[0]
    if parts[0] == ".." and len(parts) > 2 and parts[1] in folders:
        return parts[1]
    return own  # a header beside the file


def main():
    root = pathlib.Path(sys.argv[1])
    table = read_table(root / "docs" / "architecture.md")
    folders = {p.name for base in (root / "include" / "binpick", root / "src") for p in base.iterdir() if p.is_dir()}
    failures = [f"module {m}: a folder with no row in docs/architecture.md's modules table" for m in sorted(folders - table.keys())]
    failures += [f"module {m}: in the table, but there is no folder of that name" for m in sorted(table.keys() - folders)]
    for module in sorted(folders & table.keys()):
        uses = table[module][0]
        for unknown in sorted(uses - table.keys()):
            failures.append(f"module {module}: may use '{unknown}', which is no module")
        for base in (root / "include" / "binpick" / module, root / "src" / module):
            for path in sorted(base.rglob("*")) if base.is_dir() else []:
                if path.suffix not in (".hpp", ".cpp", ".h"):
                    continue
                for include in INCLUDE.findall(path.read_text(errors="replace")):
                    other = module_of(include, module, folders)
                    if other and other != module and other not in uses:
                        failures.append(f"{path.relative_to(root)}: includes \"{include}\": {module} may not use {other}")
    cmake = (root / "src" / "CMakeLists.txt").read_text()
    for target, body in re.findall(r"binpick_library\(\s*(\w+)\s+\w+([^)]*)\)", cmake):
        for source in body.split():
            module = source.split("/")[0] if "/" in source else None
            if module in table and table[module][1] != target:
                failures.append(f"src/CMakeLists.txt: {source} is built into {target}, the table puts {module} in {table[module][1]}")
    for f in failures:
        print(f)
    if failures:
        return 1
    print(f"{len(table)} modules, each including only what docs/architecture.md lets it use")
    return 0


if __name__ == "__main__":
    sys.exit(main())
