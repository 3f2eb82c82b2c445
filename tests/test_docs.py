"""The documentation site's configuration is sane, checked without building it (nor importing Sphinx).

The build itself (``python -m sphinx -W -b html docs docs/_build/html``) runs in ``.ci/run``: it
executes the gallery and checks the regenerated blocks. Here: every page the toctree lists exists
and every chapter is listed; every example has a title and prints the machine; the marked blocks
of ``docs/regen.py`` parse, and its comparison ignores only what it says it does. The words of
every page, example, docstring and ``default.toml`` comment keep issue 22's rules (tests/words.py).
"""

from __future__ import annotations

import ast
import importlib.util
import re
import sys
from pathlib import Path

import pytest

from tests.words import misworded

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = ROOT / "examples"
#: The chapters the site is made of (docs/*.md, the project's own pages).
CHAPTERS = (
    "METHOD",
    "BENCH",
    "RENDER",
    "LENS",
    "PIPELINE",
    "DATASET",
    "CAMPAIGN",
    "REPLAY",
    "SELFCAL",
    "CONVENTIONS",
    "MAP",
)

_spec = importlib.util.spec_from_file_location("avubench_docs_regen", DOCS / "regen.py")
regen = sys.modules["avubench_docs_regen"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regen)


def toctree_entries(page: Path) -> list[str]:
    """The entries of every ``{toctree}`` fence of a Markdown page."""
    entries = []
    for body in re.findall(r"```\{toctree\}\n(.*?)```", page.read_text(encoding="utf-8"), re.DOTALL):
        entries += [line.strip() for line in body.splitlines() if line.strip() and not line.startswith(":")]
    return entries


def conf_value(name: str) -> object:
    """A literal assigned at the top level of docs/conf.py."""
    tree = ast.parse((DOCS / "conf.py").read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise KeyError(name)


def test_every_toctree_entry_is_a_page_and_every_chapter_is_listed():
    entries = toctree_entries(DOCS / "index.md")
    for entry in entries:
        if entry == "auto_examples/index":  # written by sphinx-gallery from examples/README.rst
            assert (EXAMPLES / "README.rst").is_file()
            continue
        assert any((DOCS / f"{entry}{ext}").is_file() for ext in (".md", ".rst")), entry
    assert set(CHAPTERS) <= set(entries)
    # No Markdown page is left out of the site (Sphinx would warn, an error under -W).
    assert {p.stem for p in DOCS.glob("*.md")} - {"index"} <= set(entries)
    assert {"getting-started", "api", "auto_examples/index"} <= set(entries)


def test_the_extensions_and_theme_are_those_the_docs_extra_installs():
    extensions = conf_value("extensions")
    assert {"myst_parser", "numpydoc", "sphinx_gallery.gen_gallery", "sphinx.ext.autosummary"} <= set(
        extensions
    )
    assert conf_value("html_theme") == "pydata_sphinx_theme"
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"][
        "optional-dependencies"
    ]
    names = {re.split(r"[<>=!~ \[;]", req, maxsplit=1)[0].lower() for req in extra["docs"]}
    assert {"sphinx", "myst-parser", "numpydoc", "pydata-sphinx-theme", "sphinx-gallery"} <= names


@pytest.mark.parametrize("example", sorted(EXAMPLES.glob("plot_*.py")), ids=lambda p: p.name)
def test_every_example_has_a_title_and_prints_the_machine(example):
    source = example.read_text(encoding="utf-8")
    doc = ast.get_docstring(ast.parse(source), clean=False)
    assert doc, "sphinx-gallery takes the example's title from its docstring"
    lines = doc.strip("\n").splitlines()
    assert len(lines) >= 3 and lines[1] == "=" * len(lines[0]) and lines[2] == "", lines[:3]
    assert "machine_description()" in source
    # Files go to a temporary folder, not into examples/ (sphinx-gallery runs them there).
    assert "mkdtemp" in source or not re.search(r"\.save\(|folder|out_dir|frames_dir", source)


def test_the_gallery_runs_the_examples_from_the_repository_top_level():
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    assert 'HERE.parent / "examples"' in conf and '"abort_on_example_error": True' in conf
    assert len(list(EXAMPLES.glob("plot_*.py"))) >= 5


def test_every_regen_marker_opens_a_block_that_closes():
    for page in regen.pages():
        text = page.read_text(encoding="utf-8")
        found = regen.blocks(page)
        opened = re.findall(r"^<!-- regen", text, re.MULTILINE)
        assert len(found) == len(opened) == len(re.findall(r"^<!-- /regen -->$", text, re.MULTILINE)), (
            page.name
        )
        for b in found:
            assert b.command.split()[0] == "avubench" and b.body.strip(), (page.name, b.line)
    assert any(regen.blocks(p) for p in regen.pages())


def test_the_comparison_ignores_the_machine_line_round_off_and_the_time_only():
    a = "σ  │ 0.984628 │ 4.187e-12\nseconds │ 4.863208\n\nmachine: Linux x86_64, 2 cores (A), Python 3.11.7\n"
    b = "σ  │ 0.984628 │ 3.9e-13   \nseconds │ 12.5\n\nmachine: Linux aarch64, 8 cores (B), Python 3.12.1"
    assert regen.comparable(a) == regen.comparable(b)
    assert regen.comparable(a) != regen.comparable(a.replace("0.984628", "0.984629"))
    assert regen.comparable(a) != regen.comparable(a.replace("4.187e-12", "4.187e-08"))
    # Only the seconds row's own number: another row's, or a seconds column, counts.
    assert regen.comparable(a) != regen.comparable(a.replace("seconds │", "frames │"))
    assert regen.comparable("x │ seconds │ 4.8") != regen.comparable("x │ seconds │ 4.9")


def test_command_output_runs_avubench_only():
    with pytest.raises(ValueError, match="avubench command"):
        regen.command_output("rm -rf DIR")


#: The folders of the import package (``pyproject.toml``'s package-dir).
PACKAGE = ("package", "optics", "scenes", "pipeline", "bench")


def _docstrings(path: Path) -> str:
    """Every docstring of a module (the module's, its classes' and functions'), one after another."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nodes = [
        tree,
        *(n for n in ast.walk(tree) if isinstance(n, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))),
    ]
    return "\n".join(d for d in map(ast.get_docstring, nodes) if d)


#: Text the word check must find (each breaks a rule of tests/words.py; "П\u004f": Cyrillic П, Latin O) ...
MISWORDED = (
    "the seed's protocol", "σ (frames; seed-like)", "as the\nseed writes it", "seed, instrument 1: α",
    "`bench/seed_table.toml`", "the legacy path", "a legacy frame", "the PO frame", "O → KE",
    "GSP → PO nominal", "П\u004f", "\u004bЭ",
)  # fmt: skip
#: ... and text it must leave alone: random seeds, the stand, code names, embedded figures.
WELL_WORDED = (
    "--seed S", "campaign.seed's", "the same seed gives the same frames", "seed 20261213", "sensor_seed",
    "the legacy stand", "the legacy star-simulator stand", "`[legacy]`", "legacy.draws", "legacy_stand",
    "legacy\nstand",
    "the ПО frame", "C_KE", "s_PO", "`PO` in code names", "data:image/png;base64,AB+PO/KE==",
)  # fmt: skip


def test_the_word_check_finds_what_issue_22_names():
    assert [t for t in MISWORDED if not misworded(t)] == []
    assert [t for t in WELL_WORDED if misworded(t)] == []


def test_pages_examples_docstrings_and_default_toml_say_the_paper_and_spell_po_ke_in_cyrillic():
    texts = {
        p: p.read_text(encoding="utf-8")
        for p in [*DOCS.glob("*.md"), *DOCS.glob("*.rst"), ROOT / "README.md", *EXAMPLES.glob("*.py")]
    }  # an example's comments are the gallery's text
    texts |= {p: _docstrings(p) for folder in PACKAGE for p in (ROOT / folder).rglob("*.py")}
    default = (ROOT / "bench" / "default.toml").read_text(encoding="utf-8")
    texts[ROOT / "bench" / "default.toml"] = "\n".join(
        line for line in default.splitlines() if line.startswith("#")
    )
    assert len(texts) > 100
    bad = {str(p.relative_to(ROOT)): found for p, t in texts.items() if (found := misworded(t))}
    assert bad == {}
