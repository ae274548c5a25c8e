"""The layers of docs/architecture.md hold in the code: every import of the package (at the
top or inside a function, by name or through the package root's lazy exports) goes to a
layer below its own, and every module belongs to a layer. The table is read from the
document itself, so the page and the code cannot drift."""

import ast
import re
from pathlib import Path

import fdd_harness

SRC = Path(fdd_harness.__file__).parent
DOC = SRC.parents[1] / "docs" / "architecture.md"
#: ``from fdd_harness import run`` loads the module the package root exports ``run`` from
EXPORTS = {**fdd_harness._EXPORTS, **{k: m for k, (m, _) in fdd_harness._RENAMED.items()}}
#: __main__ runs the command line: the one import beside its own layer
ALLOWED = {"__main__.py:10 imports fdd_harness.cli (layer 10 -> 10)"}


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


def imports(path: Path, package: str = "fdd_harness") -> list[tuple[int, str]]:
    """(line, imported fdd_harness module) for every import in the file: absolute ones,
    relative ones resolved against ``package`` (the file's own package), and names taken
    from the package root resolved to the module it exports them from."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            if base == "fdd_harness":  # from fdd_harness import rows, versions, run
                for a in node.names:
                    if (SRC / a.name).is_dir() or (SRC / f"{a.name}.py").is_file():
                        out.append((node.lineno, f"fdd_harness.{a.name}"))
                    else:
                        out.append((node.lineno, EXPORTS.get(a.name, "fdd_harness")))
            else:
                out.append((node.lineno, base))
    return [(n, m) for n, m in out if m == "fdd_harness" or m.startswith("fdd_harness.")]


def violations(entries: list[tuple[Path, Path]], table: dict[str, int]) -> list[str]:
    """Each import that does not go down a layer, as ``file:line imports module (layer a ->
    b)``, the module's own unit excepted; ``entries``: (the file to read, where it stands in
    the package, e.g. ``output/report.py``)."""
    wrong = []
    for f, rel in entries:
        me = rel.parts[0].removesuffix(".py") if len(rel.parts) > 1 or rel.stem != "__init__" \
            else "__init__"
        package = ".".join(["fdd_harness", *rel.parts[:-1]])
        for line, mod in imports(f, package):
            other = unit_of(mod)
            if other != me and table[other] >= table[me]:
                wrong.append(f"{rel}:{line} imports {mod} (layer {table[me]} -> "
                             f"{table[other]})")
    return wrong


def test_the_document_names_every_unit_of_the_package():
    table = layers()
    assert len(set(table.values())) >= 8, table  # the table was read
    units = {p.stem if p.is_file() else p.name for p in SRC.iterdir()
             if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))}
    assert units - set(table) == set(), "units missing from docs/architecture.md"
    assert set(table) - units == set(), "docs/architecture.md names units that do not exist"


def test_every_import_goes_down_a_layer():
    files = [(f, f.relative_to(SRC)) for f in sorted(SRC.rglob("*.py"))]
    wrong = violations(files, layers())
    assert set(wrong) == ALLOWED, wrong


def test_the_check_catches_an_upward_import_however_it_is_written(tmp_path):
    """A module of the output layer that imports an experiment inside a function, through a
    relative import, or through the package root's lazy exports is caught each time."""
    table = layers()
    cases = {"def f():\n    from fdd_harness.experiments.sweep import run_sweep\n":
             "fdd_harness.experiments.sweep",
             "from ..experiments import sweep\n": "fdd_harness.experiments",
             "from fdd_harness import run\n": "fdd_harness.api"}
    for i, (code, module) in enumerate(cases.items()):
        bad = tmp_path / f"bad{i}.py"
        bad.write_text(code)
        found = violations([(bad, Path("output") / bad.name)], table)
        assert len(found) == 1 and f"imports {module} (layer 6 -> " in found[0], found
    ok = tmp_path / "ok.py"  # and a downward import is not
    ok.write_text("from fdd_harness.scoring import score_run\nfrom . import style\n")
    assert violations([(ok, Path("output") / "ok.py")], table) == []


#: What may load inside a function (outside the command line and the façade, which load each
#: command's modules when it runs): the heavy optional dependencies, the figure modules that
#: import matplotlib, the compiled CSV writer, and the replay's scenario reading (a replay
#: must not load the scenario module, and with it JSBSim, at import).
LATE = ("scipy.stats", "optuna", "distributed", "matplotlib", "tqdm", "importlib.metadata",
        "fdd_harness.output.csv_writer", "fdd_harness.output.alfa_report",
        "fdd_harness.output.bench_report", "fdd_harness.output.search_report",
        "fdd_harness.output.sweep_report", "fdd_harness.output.twin_report")
LATE_IN = {"experiments/replay.py": ("fdd_harness.config", "fdd_harness.experiments.plan",
                                     "fdd_harness.experiments.scenario")}


def late_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import inside a function of the file; ``from fdd_harness
    import alfa_report`` style imports name the module they take."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for n in ast.walk(node):
                if isinstance(n, ast.Import):
                    out += [(n.lineno, a.name) for a in n.names]
                elif isinstance(n, ast.ImportFrom):
                    out += [(n.lineno, f"{n.module}.{a.name}" if n.module == "fdd_harness.output"
                             else n.module) for a in n.names]
    return out


def test_imports_inside_functions_are_only_the_heavy_ones():
    wrong = []
    for f in sorted(SRC.rglob("*.py")):
        rel = f.relative_to(SRC).as_posix()
        if rel in ("cli.py", "api.py", "__main__.py"):  # the command line and the façade
            continue
        allowed = LATE + LATE_IN.get(rel, ())
        wrong += [f"{rel}:{line} imports {mod} inside a function" for line, mod in late_imports(f)
                  if not any(mod == a or mod.startswith(a + ".") for a in allowed)]
    assert not wrong, wrong
