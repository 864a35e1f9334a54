"""Tests of tools.doc_tables: every table of measured figures in the README and docs/ has a
generator, and the deterministic ones regenerate to exactly the text on their page."""

from __future__ import annotations

import re

import pytest

from conftest import ROOT
from tools import doc_tables as doctables
from inerter.cli.main import main
from tools.doc_tables import TABLES, blocks, regenerate, replace_block
from inerter.errors import InputError

PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))


def _on_pages() -> dict[str, str]:
    """Every block on the pages: name -> the page it is on (relative to the root)."""
    found = {}
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        assert text.count("<!-- inerter tables:") == len(blocks(text)), f"{page.name}: a marker without its end"
        for name in blocks(text):
            assert name not in found, f"the table {name} is on {found[name]} and {page.name}"
            found[name] = str(page.relative_to(ROOT))
    return found


def test_every_table_block_in_the_docs_has_a_generator_and_every_generator_a_block():
    assert _on_pages() == {name: table.path for name, table in TABLES.items()}


def test_every_generator_is_a_documented_public_function():
    for table in TABLES.values():
        assert table.generate.__name__ in doctables.__all__, table.name
        assert (table.generate.__doc__ or "").strip(), table.name


def test_a_block_is_replaced_in_place_keeping_its_indentation_and_the_rest_of_the_page():
    text = "# Page\n\n- a list item:\n\n  <!-- inerter tables: x -->\n  | old |\n  <!-- end -->\n\nafter\n"
    assert blocks(text) == {"x": "| old |\n"}
    new = replace_block(text, "x", "| a |\n| --- |\n| 1 |")
    assert new == "# Page\n\n- a list item:\n\n  <!-- inerter tables: x -->\n  | a |\n  | --- |\n  | 1 |\n  <!-- end -->\n\nafter\n"
    assert blocks(new) == {"x": "| a |\n| --- |\n| 1 |\n"}
    with pytest.raises(InputError, match="no block"):
        replace_block(text, "y", "| b |")


def test_regenerate_rewrites_only_what_changed_and_check_writes_nothing(tmp_path, monkeypatch):
    (tmp_path / "docs").mkdir()
    page = tmp_path / "docs" / "page.md"
    page.write_text("a\n<!-- inerter tables: demo -->\n| stale |\n<!-- end -->\nb\n<!-- inerter tables: clock -->\n<!-- end -->\n")
    (tmp_path / "README.md").write_text("readme\n")
    tables = {
        "demo": doctables.DocTable("demo", "docs/page.md", lambda root: "| fresh |", False, "a deterministic table"),
        "clock": doctables.DocTable("clock", "docs/page.md", lambda root: "| 1.0 s |", True, "a timing table"),
    }
    monkeypatch.setattr(doctables, "TABLES", tables)
    before = page.read_text()
    checked = regenerate(tmp_path, check=True)
    assert [(r.name, r.changed, r.written) for r in checked] == [("demo", True, False), ("clock", False, False)]
    assert page.read_text() == before  # --check writes nothing, and skips timing tables
    assert main(["tables", "--check", "--root", str(tmp_path)]) == 1
    regenerate(tmp_path)
    assert page.read_text() == "a\n<!-- inerter tables: demo -->\n| fresh |\n<!-- end -->\nb\n" \
                               "<!-- inerter tables: clock -->\n| 1.0 s |\n<!-- end -->\n"
    assert main(["tables", "--check", "--root", str(tmp_path)]) == 0
    assert [r.changed for r in regenerate(tmp_path, names=["demo"])] == [False]
    with pytest.raises(InputError, match="unknown table 'nope'"):
        regenerate(tmp_path, names=["nope"])


def test_tables_list_names_every_table_and_its_page(capsys):
    assert main(["tables", "--list"]) == 0
    out = capsys.readouterr().out
    for table in TABLES.values():
        assert re.search(rf"^{re.escape(table.name)} +{re.escape(table.path)} +(timing|checked) ", out, re.M), table.name


def _regenerates_as_on_its_page(name: str) -> None:
    table = TABLES[name]
    assert not table.timing
    page = blocks((ROOT / table.path).read_text(encoding="utf-8"))[name]
    assert table.generate(ROOT).rstrip("\n") + "\n" == page, f"{table.path}: run `inerter tables {name}`"


# about 1-2 s on a quiet 2-core machine; the rest take 4-90 s and are marked slow (crosscheck
# among them: its runs are the validation table's, which it shares in one process)
FAST = ["ratchet"]
# the findings are the README's paper command's: tests/test_readme.py checks them from its run;
# the backlash cross-check's, tests/analysis/test_crosscheck.py from its own
CHECKED_ELSEWHERE = ["findings", "backlash-crosscheck"]
SLOW = [name for name, table in TABLES.items()
        if not table.timing and not table.minutes and name not in FAST + CHECKED_ELSEWHERE]


@pytest.mark.parametrize("name", FAST)
def test_a_fast_table_regenerates_to_the_text_on_its_page(name):
    _regenerates_as_on_its_page(name)


@pytest.mark.slow
def test_every_slow_table_regenerates_to_the_text_on_its_page():
    # in one process: they share their measurements (validation, verification and the loads'
    # checks the same runs, which take 25 s more each on their own)
    stale = []
    for name in SLOW:
        table = TABLES[name]
        assert not table.timing
        page = blocks((ROOT / table.path).read_text(encoding="utf-8"))[name]
        if table.generate(ROOT).rstrip("\n") + "\n" != page:
            stale.append(f"{name} ({table.path})")
    assert stale == [], f"run `inerter tables` for: {', '.join(stale)}"


def test_a_round_off_residual_is_printed_by_its_decade_with_a_margin_and_a_floor():
    # 1.5e-12 on one machine, 1.6e-12 on another: the same page
    assert doctables._order(1.5e-12) == doctables._order(1.6e-12) == "< 1e-11"
    assert doctables._order(9.99e-15) == doctables._order(1.02e-14) == "< 1e-13"  # 45 and 46 units of rounding
    assert doctables._order(7.0e-12) == "< 1e-10"  # the decade is at least 1.5x above
    assert doctables._order(0.0) == doctables._order(2.8e-16) == "< 1e-15"
    with pytest.raises(ValueError, match="finite and >= 0"):
        doctables._order(float("nan"))
