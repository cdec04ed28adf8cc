"""The package's import graph: no cycles, and every import follows the layer table.

The checks are those of ``bench/architecture.py`` (the table of layers lives there, once). The
first tests run them on this checkout; the others build small packages in a temporary folder to
show that each check does fail when it should.
"""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "bench" / "architecture.py"

#: Layer violations in the tree today, each with what would remove it. A new violation fails
#: ``test_no_new_layer_violations``; a fixed one fails ``test_known_violations_still_exist``
#: until its line here is deleted, so this list never hides anything.
KNOWN_VIOLATIONS: dict[tuple[str, str], str] = {}


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("fm_architecture", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


arch = _load()


@pytest.fixture(scope="module")
def report():
    return arch.measure(REPO)


def test_no_import_cycles(report) -> None:
    assert report.cycles_top == [], f"import-time cycles: {report.cycles_top}"
    assert report.cycles_all == [], f"cycles through function-level imports: {report.cycles_all}"


def test_no_new_layer_violations(report) -> None:
    new = [f"{v.where()}: {v.source} -> {v.target} ({v.reason})" for v in report.violations
           if (v.source, v.target) not in KNOWN_VIOLATIONS]
    assert not new, "imports against the layer table (bench/architecture.py LAYERS):\n" + \
        "\n".join(new)


def test_known_violations_still_exist(report) -> None:
    found = {(v.source, v.target) for v in report.violations}
    fixed = sorted(set(KNOWN_VIOLATIONS) - found)
    assert not fixed, f"fixed, delete from KNOWN_VIOLATIONS in {__file__}: {fixed}"


def test_every_layer_is_in_the_table(report) -> None:
    layers = {arch.layer_of(m) for m in arch.module_names(REPO)}
    assert layers <= set(arch.LAYERS) | set(arch.BASE), sorted(layers - set(arch.LAYERS))


def test_the_docs_table_is_the_scripts_table() -> None:
    text = (REPO / "docs" / "architecture.md").read_text()
    section = text.split("## Who may import whom", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`"):
            rows[cells[0].strip("`")] = tuple(re.findall(r"`(\w+)`", cells[1]))
    assert rows == arch.LAYERS


# --- the checker itself, on small packages ----------------------------------------------------


def _tree(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_finds_a_layer_violation_with_its_line(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "freemotion/__init__.py": "",
        "freemotion/body/__init__.py": "",
        "freemotion/body/pose.py": "import numpy\n\n\nfrom freemotion.agents import session\n",
        "freemotion/agents/__init__.py": "",
        "freemotion/agents/session.py": "from freemotion.body import pose\n",
    })
    r = arch.measure(root)
    assert [(v.source, v.target, v.file, v.line, v.kind) for v in r.violations] == [
        ("freemotion.body.pose", "freemotion.agents.session", "freemotion/body/pose.py", 4, "top")]
    assert r.cycles_top == [["freemotion.agents.session", "freemotion.body.pose"]]


def test_function_level_cycle_and_kinds(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "freemotion/__init__.py": "",
        "freemotion/tracking/__init__.py": "",
        "freemotion/tracking/a.py": "from . import b\n",
        "freemotion/tracking/b.py": "def f():\n    from freemotion.tracking.a import X\n",
    })
    r = arch.measure(root)
    assert (r.edges_top, r.edges_function) == (1, 1)
    assert r.function_imports_by_module == {"freemotion.tracking.b": 1}
    assert r.cycles_top == []  # no cycle at import time …
    assert r.cycles_all == [["freemotion.tracking.a", "freemotion.tracking.b"]]  # … but a cycle
    assert r.violations == [] and not r.ok


def test_type_checking_imports_do_not_count(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "freemotion/__init__.py": "",
        "freemotion/physics/__init__.py": "",
        "freemotion/physics/sim.py": (
            "from typing import TYPE_CHECKING\n"
            "if TYPE_CHECKING:\n    from freemotion.tracking import base\n"
            "else:\n    from freemotion.motion import clip\n"),
        "freemotion/tracking/__init__.py": "",
        "freemotion/tracking/base.py": "",
        "freemotion/motion/__init__.py": "",
        "freemotion/motion/clip.py": "",
    })
    r = arch.measure(root)
    assert [(v.target, v.line) for v in r.violations] == [("freemotion.motion.clip", 5)]


def test_string_imports_and_unknown_layers(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "freemotion/__init__.py": "",
        "freemotion/llm/__init__.py": (
            "import importlib\nNAMES = ('freemotion.motion',)\n"
            "def load():\n    return [importlib.import_module(n) for n in NAMES]\n"),
        "freemotion/motion/__init__.py": "",
        "freemotion/shiny/__init__.py": "from freemotion import llm\n",
    })
    r = arch.measure(root)
    got = sorted((v.source, v.target, v.kind, v.reason.split(" ")[0]) for v in r.violations)
    assert got == [("freemotion.llm", "freemotion.motion", "string", "llm"),
                   ("freemotion.shiny", "freemotion.llm", "top", "layer")]


def test_sizes_charge_nested_functions_to_themselves(tmp_path: Path) -> None:
    body = "\n".join(f"        x{i} = {i}" for i in range(10))
    root = _tree(tmp_path, {
        "freemotion/__init__.py": "",
        "freemotion/cli.py": f"def register(app):\n    y = 1\n    def cmd():\n{body}\n",
        "freemotion/data/notes.py": "from freemotion import cli\n",  # no __init__: a script
    })
    r = arch.measure(root)
    sizes = {f.name: (f.lines, f.own_lines) for f in r.largest_functions}
    assert sizes == {"freemotion.cli:register": (13, 2), "freemotion.cli:register.cmd": (11, 11)}
    assert r.scripts_not_checked == ["freemotion/data/notes.py"]
    assert r.modules == 2


def test_command_line_json(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, str(SCRIPT), "--json", "--top", "3"],
                          capture_output=True, text=True, timeout=120, check=False)
    data = json.loads(proc.stdout)
    assert proc.returncode == (0 if data["ok"] else 1)
    assert len(data["largest_functions"]) == 3 and len(data["largest_files"]) == 3
    assert data["modules"] > 100 and data["edges_function"] > 0
    bad = subprocess.run([sys.executable, str(SCRIPT), "--root", str(tmp_path)],
                         capture_output=True, text=True, timeout=120, check=False)
    assert bad.returncode == 2 and "no freemotion/ folder" in bad.stderr
