"""The layers of docs/architecture.md hold in the code: every import of the package (at the
top or inside a function) goes to a layer below its own, and every module belongs to a
layer. The table is read from the document itself, so the page and the code cannot drift."""

import ast
import re
from pathlib import Path

import fdd_harness

SRC = Path(fdd_harness.__file__).parent
DOC = SRC.parents[1] / "docs" / "architecture.md"


def layers() -> dict[str, int]:
    """Each unit (a top-level module or package of fdd_harness) and its layer's number."""
    out = {}
    for line in DOC.read_text().splitlines():
        m = re.match(r"\| (\d+) [a-z]+ \| (.+?) \|", line)
        if m:
            for unit in re.findall(r"`([a-z_]+)`", m.group(2)):
                out[unit] = int(m.group(1))
    return out


def unit_of(dotted: str) -> str:
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, imported fdd_harness module) for every import in the file."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module == "fdd_harness":  # from fdd_harness import rows, __version__
                out += [(node.lineno, f"fdd_harness.{a.name}" if (SRC / a.name).exists()
                         or (SRC / f"{a.name}.py").exists() else "fdd_harness")
                        for a in node.names]
            else:
                out.append((node.lineno, node.module))
    return [(n, m) for n, m in out if m == "fdd_harness" or m.startswith("fdd_harness.")]


def test_the_document_names_every_unit_of_the_package():
    table = layers()
    assert len(set(table.values())) >= 8, table  # the table was read
    units = {p.stem if p.is_file() else p.name for p in SRC.iterdir()
             if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))}
    assert units - set(table) == set(), "units missing from docs/architecture.md"
    assert set(table) - units == set(), "docs/architecture.md names units that do not exist"


def test_every_import_goes_down_a_layer():
    table = layers()
    wrong = []
    for f in sorted(SRC.rglob("*.py")):
        rel = f.relative_to(SRC)
        me = rel.parts[0].removesuffix(".py") if len(rel.parts) > 1 or rel.stem != "__init__" \
            else "__init__"
        for line, mod in imports(f):
            other = unit_of(mod)
            if other != me and table[other] >= table[me]:
                wrong.append(f"{rel}:{line} imports {mod} (layer {table[me]} -> "
                             f"{table[other]})")
    # __main__ runs the command line: the one import beside its own layer
    assert wrong == ["__main__.py:3 imports fdd_harness.cli (layer 10 -> 10)"], wrong


def test_the_check_can_fail(tmp_path):
    """A module that imports upward is caught (the scan reads imports inside functions)."""
    bad = tmp_path / "bad.py"
    bad.write_text("def f():\n    from fdd_harness.experiments.sweep import run_sweep\n")
    assert imports(bad) == [(2, "fdd_harness.experiments.sweep")]
    table = layers()
    assert table[unit_of("fdd_harness.experiments.sweep")] > table["output"]
