"""The package's shape, measured: import graph, cycles, layer rules, function and file sizes.

    python bench/architecture.py            # a readable report
    python bench/architecture.py --json     # one JSON object
    python bench/architecture.py --top 20   # longer size lists

Reads ``freemotion/`` with :mod:`ast` only (nothing is imported, so it needs no dependencies and
runs in a second). Every ``import``/``from … import`` of a ``freemotion`` module is an edge,
marked *top-level* (runs when the module is imported: module body, class bodies, top-level
``if``/``try``) or *function-level* (inside a ``def``: a lazy import). Imports under
``if TYPE_CHECKING:`` are left out (they never run). A module that calls
``importlib.import_module``/``__import__`` also gets a *string* edge for every string constant
in it that names a ``freemotion`` module, so a dependency cannot hide behind a string.

Checks (the exit status is 1 when one fails, so the script also serves as a CI step):

* **cycles**: strongly connected components of more than one module (Tarjan), separately for
  the top-level graph (an import-time cycle) and for all edges (a dependency cycle);
* **layers**: every edge between two layers must follow :data:`LAYERS`, the design notes'
  table ("Layout") written once, as data (``docs/architecture.md`` shows it). A layer may use the
  layers it lists, the ones those list, and so on; every layer may use :data:`BASE`.

Sizes: the longest functions by their *own* lines (a function's lines minus those of the
functions and classes nested in it, so ``register(app)`` is not charged for the commands it
defines), and the longest files.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys
from collections.abc import Iterator, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path

PACKAGE = "freemotion"

#: The layers and the layers each may import (design notes, "Layout"). A layer is a subpackage
#: (``freemotion/body/`` → ``body``) or a top-level module (``freemotion/cli.py`` → ``cli``);
#: the package's own ``__init__`` (``freemotion.generate``) belongs to ``api``.
LAYERS: dict[str, tuple[str, ...]] = {
    "body": (),                                   # numpy, mujoco; nothing of agents
    "commands": ("body", "render"),               # `freemotion pose` draws each step
    "render": ("body",),
    "llm": (),                                    # nothing of motion
    "agents": ("body", "commands", "render", "llm"),
    "motion": ("body", "render"),                 # video export renders frames
    "physics": ("body",),                         # the simulation; never tracking
    "tracking": ("physics", "motion"),            # never agents
    # Not in the design table: the offline HTML viewer of clips (and scenes), drawn like render.
    "viewer": ("render", "motion", "physics"),
    "pipeline": ("agents", "motion", "physics", "tracking", "render", "viewer"),
    "tasks": ("pipeline",),
    "batch": ("pipeline",),
    "api": ("pipeline", "tasks", "batch"),
    "cli": ("api",),
}
#: Layers every layer may import: the exception root, where shared files live, the progress
#: events (plain data; the display that reads them is in pipeline) and atomic file writes.
BASE: tuple[str, ...] = ("errors", "paths", "progress", "atomic")


@dataclass(frozen=True)
class Edge:
    """One import of a ``freemotion`` module by another (``line`` in ``file``)."""

    source: str
    target: str
    file: str
    line: int
    kind: str  # "top" | "function" | "string"


@dataclass(frozen=True)
class Violation:
    """An edge that breaks :data:`LAYERS` (or whose layer the table does not know)."""

    source: str
    target: str
    file: str
    line: int
    kind: str
    source_layer: str
    target_layer: str
    reason: str

    def where(self) -> str:
        return f"{self.file}:{self.line}"


@dataclass(frozen=True)
class FunctionSize:
    name: str  # module:Qualified.name
    file: str
    line: int
    lines: int
    own_lines: int


@dataclass(frozen=True)
class FileSize:
    file: str
    lines: int
    functions: int


@dataclass
class Package:
    """What :func:`collect` reads from the tree."""

    modules: dict[str, Path]
    edges: list[Edge]
    functions: list[FunctionSize]
    files: list[FileSize]
    statements_top: int  # import statements of any package, at import time
    statements_function: int  # … inside functions
    scripts: list[str]


@dataclass
class Report:
    """Everything the script measures; ``--json`` prints it as one object."""

    modules: int
    lines: int
    import_statements_top: int
    import_statements_function: int
    edges_top: int
    edges_function: int
    edges_string: int
    cycles_top: list[list[str]]
    cycles_all: list[list[str]]
    violations: list[Violation]
    layer_edges: dict[str, list[str]]
    function_imports_by_module: dict[str, int]
    functions: int
    functions_over_50_lines: int
    functions_over_100_lines: int
    largest_functions: list[FunctionSize]
    largest_files: list[FileSize]
    scripts_not_checked: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not (self.cycles_all or self.cycles_top or self.violations)


# --- reading the package ----------------------------------------------------------------------


def _in_packages(root: Path, path: Path) -> bool:
    """Whether every folder from ``freemotion/`` down to ``path`` is a regular package."""
    folder = path.parent
    while True:
        if not (folder / "__init__.py").is_file():
            return False
        if folder == root / PACKAGE:
            return True
        folder = folder.parent


def scripts(root: Path) -> list[Path]:
    """``.py`` files under ``freemotion/`` in a folder that is not a package (data folders such
    as a checkpoint's provenance script): not modules, so not checked."""
    return [p for p in sorted((root / PACKAGE).rglob("*.py")) if not _in_packages(root, p)]


def module_names(root: Path) -> dict[str, Path]:
    """Every module of the package under ``root`` (the folder holding ``freemotion/``) → file."""
    out: dict[str, Path] = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        if not _in_packages(root, path):
            continue
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.Module) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
    """Each import statement and whether it sits inside a function; skips TYPE_CHECKING blocks."""

    def walk(nodes: list[ast.AST], in_function: bool
             ) -> Iterator[tuple[ast.Import | ast.ImportFrom, bool]]:
        for node in nodes:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                yield node, in_function
            elif isinstance(node, ast.If) and _is_type_checking(node.test):
                yield from walk(list(node.orelse), in_function)  # the else branch does run
            else:
                inner = in_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                yield from walk(list(ast.iter_child_nodes(node)), inner)

    yield from walk(list(tree.body), False)


def _resolve(module: str, is_package: bool, node: ast.Import | ast.ImportFrom,
             known: Mapping[str, Path]) -> Iterator[str]:
    """The ``freemotion`` modules an import statement names (``from a import b`` → ``a.b`` when
    that is a module, else ``a``)."""
    if isinstance(node, ast.Import):
        for alias in node.names:
            if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                yield alias.name
        return
    if node.level:  # relative: from the importing module's package
        base = module.split(".") if is_package else module.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        prefix = ".".join(base + ([node.module] if node.module else []))
    else:
        prefix = node.module or ""
    if not (prefix == PACKAGE or prefix.startswith(PACKAGE + ".")):
        return
    for alias in node.names:
        full = f"{prefix}.{alias.name}"
        yield full if full in known else prefix


def _string_modules(tree: ast.Module, known: Mapping[str, Path]) -> Iterator[tuple[str, int]]:
    """Module names held in string constants, in a module that imports by name."""
    calls = any(isinstance(n, ast.Call) and (
        (isinstance(n.func, ast.Attribute) and n.func.attr == "import_module")
        or (isinstance(n.func, ast.Name) and n.func.id in ("import_module", "__import__")))
        for n in ast.walk(tree))
    if not calls:
        return
    for n in ast.walk(tree):
        if isinstance(n, ast.Constant) and isinstance(n.value, str) and n.value in known:
            yield n.value, n.lineno


_DEFS = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)


def _span(node: ast.AST) -> int:
    return node.end_lineno - node.lineno + 1  # type: ignore[attr-defined]


def _direct_defs(node: ast.AST) -> Iterator[ast.AST]:
    """The functions and classes defined in ``node`` that are not inside another one of them."""
    for child in ast.iter_child_nodes(node):
        if isinstance(child, _DEFS):
            yield child
        else:
            yield from _direct_defs(child)


def _sizes(module: str, file: str, tree: ast.Module) -> Iterator[FunctionSize]:
    """Every function (methods and nested functions included) with its lines and own lines."""

    def walk(node: ast.AST, qual: str) -> Iterator[FunctionSize]:
        for d in _direct_defs(node):
            name = f"{qual}.{d.name}" if qual else d.name  # type: ignore[attr-defined]
            if not isinstance(d, ast.ClassDef):
                own = _span(d) - sum(_span(n) for n in _direct_defs(d))
                yield FunctionSize(f"{module}:{name}", file, d.lineno,  # type: ignore[attr-defined]
                                   _span(d), own)
            yield from walk(d, name)

    yield from walk(tree, "")


# --- layers and cycles ------------------------------------------------------------------------


def layer_of(module: str) -> str:
    """``freemotion.tracking.learned.ppo`` → ``tracking``; ``freemotion`` → ``api``."""
    parts = module.split(".")
    return "api" if len(parts) == 1 else parts[1]


def allowed_layers(layers: Mapping[str, tuple[str, ...]] = LAYERS,
                   base: tuple[str, ...] = BASE) -> dict[str, set[str]]:
    """Each layer's allowed targets: itself, the base, and its table entry followed through."""
    out: dict[str, set[str]] = {}
    for name in layers:
        seen: set[str] = set()
        todo = [name]
        while todo:
            cur = todo.pop()
            if cur in seen:
                continue
            seen.add(cur)
            todo.extend(layers.get(cur, ()))
        out[name] = seen | set(base)
    for name in base:
        out[name] = {name}
    return out


def check_layers(edges: list[Edge], layers: Mapping[str, tuple[str, ...]] = LAYERS,
                 base: tuple[str, ...] = BASE) -> list[Violation]:
    allowed = allowed_layers(layers, base)
    bad: list[Violation] = []
    for e in edges:
        src, dst = layer_of(e.source), layer_of(e.target)
        if src == dst:
            continue
        if src not in allowed:
            reason = f"layer {src!r} is not in the table (add it to LAYERS)"
        elif dst not in allowed:
            reason = f"layer {dst!r} is not in the table (add it to LAYERS)"
        elif dst in allowed[src]:
            continue
        else:
            listed = ", ".join(layers[src])
            reason = (f"{src} may import {listed} (transitively), " if listed else
                      f"{src} may import only ") + ", ".join(base)
        bad.append(Violation(e.source, e.target, e.file, e.line, e.kind, src, dst, reason))
    return bad


def cycles(nodes: list[str], edges: list[Edge]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative), sorted."""
    succ: dict[str, list[str]] = {n: [] for n in nodes}
    for e in edges:
        if e.source != e.target:
            succ.setdefault(e.source, []).append(e.target)
            succ.setdefault(e.target, [])
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []
    counter = 0
    for start in sorted(succ):
        if start in index:
            continue
        work = [(start, iter(sorted(set(succ[start]))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        comp.append(m)
                        if m == node:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
            elif child not in index:
                index[child] = low[child] = counter
                counter += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(set(succ[child])))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return sorted(found)


# --- the report -------------------------------------------------------------------------------


def collect(root: Path) -> Package:
    """Modules, import edges, import statements, function and file sizes under ``root``."""
    known = module_names(root)
    edges: list[Edge] = []
    functions: list[FunctionSize] = []
    files: list[FileSize] = []
    statements = {False: 0, True: 0}
    for module, path in known.items():
        rel = path.relative_to(root).as_posix()
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text, filename=rel)
        is_package = path.name == "__init__.py"
        seen: set[tuple[str, int, str]] = set()
        for node, in_function in _imports(tree):
            statements[in_function] += 1
            for target in _resolve(module, is_package, node, known):
                kind = "function" if in_function else "top"
                if target != module and target in known and (target, node.lineno, kind) not in seen:
                    seen.add((target, node.lineno, kind))
                    edges.append(Edge(module, target, rel, node.lineno, kind))
        for target, line in _string_modules(tree, known):
            if target != module:
                edges.append(Edge(module, target, rel, line, "string"))
        sizes = list(_sizes(module, rel, tree))
        functions += sizes
        files.append(FileSize(rel, len(text.splitlines()), len(sizes)))
    return Package(known, edges, functions, files, statements[False], statements[True],
                   [p.relative_to(root).as_posix() for p in scripts(root)])


def measure(root: Path, top: int = 10) -> Report:
    """Read the tree under ``root`` and run every check; ``top`` entries per size list."""
    pkg = collect(root)
    edges = pkg.edges
    by_module: dict[str, int] = {}
    for e in edges:
        if e.kind == "function":
            by_module[e.source] = by_module.get(e.source, 0) + 1
    layer_edges: dict[str, set[str]] = {}
    for e in edges:
        a, b = layer_of(e.source), layer_of(e.target)
        if a != b:
            layer_edges.setdefault(a, set()).add(b)
    nodes = sorted(pkg.modules)
    return Report(
        modules=len(pkg.modules),
        lines=sum(f.lines for f in pkg.files),
        import_statements_top=pkg.statements_top,
        import_statements_function=pkg.statements_function,
        edges_top=sum(e.kind == "top" for e in edges),
        edges_function=sum(e.kind == "function" for e in edges),
        edges_string=sum(e.kind == "string" for e in edges),
        cycles_top=cycles(nodes, [e for e in edges if e.kind == "top"]),
        cycles_all=cycles(nodes, edges),
        violations=check_layers(edges),
        layer_edges={k: sorted(v) for k, v in sorted(layer_edges.items())},
        function_imports_by_module=dict(sorted(by_module.items(), key=lambda kv: (-kv[1], kv[0]))),
        functions=len(pkg.functions),
        functions_over_50_lines=sum(f.own_lines > 50 for f in pkg.functions),
        functions_over_100_lines=sum(f.own_lines > 100 for f in pkg.functions),
        largest_functions=sorted(pkg.functions, key=lambda f: (-f.own_lines, f.name))[:top],
        largest_files=sorted(pkg.files, key=lambda f: (-f.lines, f.file))[:top],
        scripts_not_checked=pkg.scripts,
    )


def format_text(r: Report, top: int) -> str:
    lines = [f"modules: {r.modules} ({r.lines} lines)",
             (f"import statements: {r.import_statements_top} top-level, "
              f"{r.import_statements_function} inside functions"),
             (f"imports of freemotion modules: {r.edges_top} top-level, {r.edges_function} "
              f"inside functions, {r.edges_string} by string")]
    for label, cyc in (("top-level", r.cycles_top), ("all edges", r.cycles_all)):
        lines.append(f"cycles ({label}): {len(cyc)}")
        lines += [f"  {' -> '.join(c)}" for c in cyc]
    lines.append(f"layer violations: {len(r.violations)}")
    lines += [f"  {v.where()}: {v.source} -> {v.target} ({v.kind}; {v.reason})"
              for v in r.violations]
    lines.append("layer graph (who imports whom):")
    lines += [f"  {a} -> {', '.join(b)}" for a, b in r.layer_edges.items()]
    lines.append(f"imports inside functions, by module (top {top}):")
    lines += [f"  {n:4d}  {m}" for m, n in list(r.function_imports_by_module.items())[:top]]
    lines.append(f"functions: {r.functions}; over 50 own lines: {r.functions_over_50_lines}, "
                 f"over 100: {r.functions_over_100_lines}")
    lines.append(f"largest functions (own lines / with nested; top {top}):")
    lines += [f"  {f.own_lines:4d} / {f.lines:4d}  {f.file}:{f.line}  {f.name.split(':')[1]}"
              for f in r.largest_functions]
    lines.append(f"largest files (lines; top {top}):")
    lines += [f"  {f.lines:5d}  {f.file}" for f in r.largest_files]
    if r.scripts_not_checked:
        lines.append("scripts outside the packages (not modules, not checked): "
                     + ", ".join(r.scripts_not_checked))
    n_cycles = len(r.cycles_top) + len(r.cycles_all)
    lines.append("ok: no cycles, no layer violations" if r.ok else
                 f"FAILED: {n_cycles} cycles, {len(r.violations)} layer violations (above)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--top", type=int, default=10, help="entries in the size lists (10)")
    parser.add_argument("--root", type=Path, default=Path(__file__).resolve().parents[1],
                        help="the folder holding freemotion/ (default: this checkout)")
    args = parser.parse_args(argv)
    if args.top < 1:
        parser.error(f"--top must be at least 1, got {args.top}")
    if not (args.root / PACKAGE).is_dir():
        parser.error(f"--root {args.root} has no {PACKAGE}/ folder")
    report = measure(args.root, args.top)
    if args.json:
        data = asdict(report)
        data["ok"] = report.ok
        print(json.dumps(data, indent=2))
    else:
        print(format_text(report, args.top))
    return 0 if report.ok else 1


if __name__ == "__main__":
    sys.exit(main())
