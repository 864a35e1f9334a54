"""What the package computes is the same to the bit as when `tests/data/output_hashes.json`
was stored (`python -m tools.output_hashes --write`, before the redesign of the house):
`simulate` of every model with both engines and one record spectrum here; the paper's data
in `tests/test_readme.py`, which runs the README's `inerter paper` once."""

from __future__ import annotations

import pytest

from tools import output_hashes


@pytest.fixture(scope="module")
def stored() -> dict:
    data = output_hashes.stored()
    if data["versions"] != output_hashes.versions():  # the bits belong to those versions
        pytest.skip(f"stored with {data['versions']}, installed {output_hashes.versions()}: "
                    "compare by hand and store again with `python -m tools.output_hashes --write`")
    return data["hashes"]


def test_simulate_of_every_model_with_both_engines_is_unchanged_to_the_bit(stored):
    computed = output_hashes.simulate_hashes()
    assert sorted(computed) == sorted(k for k in stored if k.startswith("simulate/"))
    assert {k: v for k, v in computed.items() if stored[k] != v} == {}


def test_the_record_spectrum_of_five_designs_is_unchanged_to_the_bit(stored):
    assert output_hashes.spectrum_hashes() == {"spectrum/elcentro": stored["spectrum/elcentro"]}
