"""The package's contract: one import package ``avubench``, and layers that import only downwards.

``optics`` ← ``scenes``, ``pipeline`` ← ``bench``: ``optics`` imports no other layer, ``scenes`` and
``pipeline`` import ``optics`` (and themselves) only, and neither writes files. Every import of
the project, in the package, tests and benchmarks, goes through ``avubench.``.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("optics", "scenes", "pipeline", "bench")
#: What each layer may import of the project (besides itself).
ALLOWED = {
    "optics": set(),
    "scenes": {"optics"},
    "pipeline": {"optics"},
    "bench": {"optics", "scenes", "pipeline"},
}
#: Calls that write files; the lower layers return data and leave writing to ``bench``.
WRITERS = {"savefig", "imwrite", "write_text", "write_bytes", "to_parquet", "save", "savez", "tofile"}


def _imports(path: Path) -> list[tuple[int, str]]:
    """Every module named by an import statement of ``path`` (any depth), with its line."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.lineno, node.module))
            out += [(node.lineno, f"{node.module}.{a.name}") for a in node.names]
    return out


def _py_files(*folders: str) -> list[Path]:
    return sorted(p for f in folders for p in (ROOT / f).rglob("*.py"))


@pytest.mark.parametrize("layer", LAYERS)
def test_each_layer_imports_only_the_layers_below_it(layer):
    bad = []
    for path in _py_files(layer):
        for line, name in _imports(path):
            parts = name.split(".")
            other = parts[1] if parts[0] == "avubench" and len(parts) > 1 else None
            if other in LAYERS and other != layer and other not in ALLOWED[layer]:
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "\n".join(bad)


def test_every_project_import_goes_through_the_avubench_package():
    bad = [
        f"{path.relative_to(ROOT)}:{line} imports {name}"
        for path in _py_files(*LAYERS, "package", "tests", "benchmarks")
        for line, name in _imports(path)
        if name.split(".")[0] in LAYERS
    ]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("layer", ["optics", "scenes", "pipeline"])
def test_the_lower_layers_write_no_files(layer):
    bad = []
    for path in _py_files(layer):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
                modes = [a.value for a in node.args[1:2] if isinstance(a, ast.Constant)]
                modes += [
                    k.value.value
                    for k in node.keywords
                    if k.arg == "mode" and isinstance(k.value, ast.Constant)
                ]
                if name in WRITERS or (name == "open" and any(set("wax") & set(str(m)) for m in modes)):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} calls {name}")
    assert not bad, "\n".join(bad)


def test_the_checker_sees_a_forbidden_import(tmp_path):
    # The AST walk must find imports inside functions too, where lazy imports hide.
    p = tmp_path / "m.py"
    p.write_text("def f():\n    from avubench.bench.config import BenchConfig\n", encoding="utf-8")
    assert (2, "avubench.bench.config") in _imports(p)


def test_the_wheel_holds_the_avubench_package_alone(tmp_path):
    # Built from a copy: setuptools writes build/ and *.egg-info beside the sources it builds.
    skip = (".venv", ".git", "build", "*.egg-info", "__pycache__", ".*_cache", "avubench-demo", "out")
    src, wheels = tmp_path / "src", tmp_path / "wheels"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*skip))
    pip = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels)]
    r = subprocess.run(
        [*pip, str(src)], capture_output=True, text=True, timeout=300, env={**os.environ, "PIP_NO_INDEX": "1"}
    )
    assert r.returncode == 0, r.stdout + r.stderr
    (wheel,) = wheels.glob("avubench-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"avubench"}
    for layer in LAYERS:
        assert f"avubench/{layer}/__init__.py" in names
    assert "avubench/bench/default.toml" in names
    assert "avubench/optics/data/spectra/red-led.csv" in names  # the shipped spectrum (package data)


def test_avubench_runs_from_a_folder_that_shadows_its_layers(tmp_path):
    # A user's own optics/, scenes/, pipeline/ and bench/ folders beside their script must not
    # break avubench (python -m puts the current folder first on sys.path).
    for name in LAYERS:
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text("raise ImportError('the user folder was imported')\n")
    r = subprocess.run(
        [sys.executable, "-m", "avubench", "predict", "--json"], cwd=tmp_path, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert '"spot_x_px"' in r.stdout


def test_output_knows_no_study_and_budget_and_campaign_make_no_cycle():
    """Output (``bench/output``) knows tables, figures and plain rows, never a study's type; the budget
    imports nothing of the campaign that runs it; the campaign writes no other study's file (its
    ``table.toml`` is :meth:`LaunchStatistics.table_toml`, not fit-table's writer)."""
    bad = [
        f"{path.relative_to(ROOT)}:{line} imports {name}"
        for path in _py_files("bench/output")
        for line, name in _imports(path)
        if name.startswith("avubench.bench.studies")
    ]
    bad += [
        f"bench/studies/budget.py:{line} imports {name}"
        for line, name in _imports(ROOT / "bench/studies/budget.py")
        if name.startswith("avubench.bench.studies.campaign")
    ]
    bad += [
        f"bench/studies/campaign.py:{line} imports {name}"
        for line, name in _imports(ROOT / "bench/studies/campaign.py")
        if name.startswith("avubench.bench.studies.fit_table")
    ]
    assert not bad, "\n".join(bad)
