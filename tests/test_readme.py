"""Tests of the README as a front door: its size, its Python quick start, its two commands
and the links of the README and docs/ pages.

The quick start and the commands run as a newcomer types them (the commands from the repo
root, the quick start in an empty folder), each in its own process with the test's Python.
`inerter paper` writes to a temporary folder (its `-o` and `--recordings` are appended, and
argparse keeps the last value), so the run leaves the checkout as it was.
"""

from __future__ import annotations

import csv
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
MAX_BYTES = 10 * 1024

FENCE = re.compile(r"^```[^\n]*\n.*?^```[ \t]*$", re.MULTILINE | re.DOTALL)
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def _text() -> str:
    return README.read_text(encoding="utf-8")


def _python_block() -> str:
    """The README's first ```python block."""
    match = re.search(r"^```python\n(.*?)^```", _text(), re.MULTILINE | re.DOTALL)
    assert match, "README.md has no ```python block"
    return match.group(1)


def _command(marker: str) -> str:
    """The line after `marker` (a comment line of a shell block), as CI's `.ci/run` reads
    '# run the tests'."""
    lines = _text().splitlines()
    assert lines.count(marker) == 1, f"README.md: {marker!r} must be on exactly one line"
    return lines[lines.index(marker) + 1]


def _argv(command: str) -> list[str]:
    """The command's words, with `.venv/bin/inerter` (or `inerter`) as the console script
    of the Python running the tests."""
    argv = shlex.split(command)
    assert argv[0] in (".venv/bin/inerter", "inerter"), f"not an inerter command: {command!r}"
    script = Path(sys.executable).parent / "inerter"
    if not script.exists():
        found = shutil.which("inerter")
        assert found, "the inerter console script is not installed"
        script = Path(found)
    return [str(script)] + argv[1:]


def _run(argv: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess:
    result = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert result.returncode == 0, f"{shlex.join(argv)} exited {result.returncode}:\n{result.stdout}\n{result.stderr}"
    return result


def test_readme_is_at_most_10_kib():
    size = len(README.read_bytes())
    assert size <= MAX_BYTES, f"README.md is {size} bytes, more than {MAX_BYTES}: move detail into docs/"


def test_ci_reads_the_test_command():
    # .ci/run takes the line after '# run the tests'
    command = _command("# run the tests")
    assert "pip install -e '.[test]'" in command and "pytest" in command


def test_quick_start_runs_as_written(tmp_path):
    code = _python_block()
    assert len(code.splitlines()) <= 10, "the quick start is ten lines"
    script = tmp_path / "quick_start.py"
    script.write_text(code, encoding="utf-8")
    result = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, f"the quick start failed:\n{result.stdout}\n{result.stderr}"
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 3, result.stdout

    # the two engines' peak displacements, as the comment in the README states them
    reduced, mujoco = (float(x) for x in lines[0].split())
    stated = re.search(r"# ([0-9.]+) m and ([0-9.]+) m", code)
    assert stated, "the quick start's comment on the peaks is gone"
    assert abs(reduced - float(stated.group(1))) <= 5e-6
    assert abs(mujoco - float(stated.group(2))) <= 5e-6
    # idle generators: the hardware is eqs 26-27, the peaks 2.3e-3 apart with clutch locks (3e-4
    # with the viscous sprag; over the history 1.1e-2: the braking table, docs/ratcheted-pair.md)
    assert abs(mujoco - reduced) <= 3e-3 * reduced

    # a clutch torque in N m, and many named channels
    torque, unit_n, unit_m, count = lines[1].split()
    assert float(torque) > 0 and (unit_n, unit_m) == ("N", "m") and int(count) > 10

    # the CSV it wrote where it ran, and the pair below the bare storey in peak PSA
    assert (tmp_path / "pair.csv").is_file()
    bare, pair = (float(x) for x in lines[2].strip("[] ").split())
    assert 0.1 < bare < 5.0 and 0 < pair < bare


def test_simulate_command_runs_as_written():
    result = _run(_argv(_command("# simulate a device")), ROOT, timeout=600)
    peak_u = re.search(r"peak u\s+([0-9.eE+-]+) m", result.stdout)
    assert peak_u, result.stdout
    stated = re.search(r"# ([0-9.]+) m and", _python_block())
    assert abs(float(peak_u.group(1)) - float(stated.group(1))) <= 5e-6  # the same pair, the same pulse


@pytest.mark.slow
def test_paper_command_runs_as_written(tmp_path):
    out, recordings = tmp_path / "paper", tmp_path / "recordings"
    argv = _argv(_command("# reproduce the paper")) + ["-o", str(out), "--recordings", str(recordings)]
    _run(argv, ROOT, timeout=1800)
    for name in ("fig4", "fig5", "fig6", "fig8", "fig6_hardware"):
        assert (out / f"{name}.png").is_file() and (out / f"{name}.csv").is_file(), name
    assert sorted(p.name for p in recordings.glob("*.rrd")), "no recordings written"

    # the verdicts it computed agree with the README's findings table
    with open(out / "findings.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    computed = {row["claim"]: row["holds"] for row in rows}
    assert computed and set(computed.values()) <= {"yes", "partly"}, computed
    table = dict(re.findall(r"^\| (Fig [^|]*?) \| (yes|partly|no) \|", _text(), re.MULTILINE))
    shared = set(table) & set(computed)
    assert len(shared) >= 6, f"the README's table names few of the findings verbatim: {sorted(table)}"
    for claim in shared:
        assert table[claim] == computed[claim], claim
    # and the README's findings table is this run's, as `inerter tables findings` writes it (the
    # doc-table test leaves it to this test: it is the same 60-point computation)
    from tools import doc_tables

    block = doc_tables.blocks(_text())["findings"]
    assert doc_tables.findings_rows_table(rows).rstrip("\n") + "\n" == block, "run `inerter tables findings`"

    # and its data is the paper's data as stored before the house was redesigned, to the bit
    from tools import output_hashes

    stored = output_hashes.stored()
    if stored["versions"] != output_hashes.versions():  # the bits belong to those versions
        pytest.skip(f"the paper's data is not compared to its hashes: they were stored with {stored['versions']}, "
                    f"installed are {output_hashes.versions()} (compare by hand, then store them again)")
    paper = {k: v for k, v in stored["hashes"].items() if k.startswith("paper/")}
    computed = output_hashes.paper_hashes(out)
    assert sorted(computed) == sorted(paper)
    assert {k: v for k, v in computed.items() if paper[k] != v} == {}


def _slug(heading: str) -> str:
    """GitHub's anchor for a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())  # drops punctuation, backticks
    return text.replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    seen: dict[str, int] = {}
    out = set()
    for heading in re.findall(r"^#{1,6} +(.+?) *#*$", text, re.MULTILINE):
        slug = _slug(heading)
        out.add(slug if slug not in seen else f"{slug}-{seen[slug]}")
        seen[slug] = seen.get(slug, 0) + 1
    return out


PAGES = [README] + sorted(DOCS.rglob("*.md")) + sorted((ROOT / "models").rglob("README.md"))


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_relative_links_resolve(page):
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    broken = []
    for target in LINK.findall(text):
        if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        if not file.exists():
            broken.append(f"{target} (no {file})")
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(f"{target} (no heading #{anchor} in {file.name})")
        elif ROOT not in file.parents and file != ROOT:
            broken.append(f"{target} (outside the repository)")
    assert not broken, f"{page.relative_to(ROOT)}: broken links: " + "; ".join(broken)
