"""The scenario reference covers exactly the keys the parser accepts.

The keys come from the parser's own tables (the ``const *_KEYS`` arrays of
rust/tubdrum/src/scenario/mod.rs); their descriptions from docs/schema_fields.toml, which
docs/gen_schema.py turns into docs/scenario.md.
"""

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("gen_schema", ROOT / "docs" / "gen_schema.py")
gen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(gen)


def test_tables_found():
    keys = gen.parser_keys()
    for table in ("TOP", "TUB", "DRUM", "SPRING", "DAMPER", "UNBALANCE", "PROBE", "OPERATION", "ENVIRONMENT"):
        assert keys.get(table), table
    assert "preload" in keys["SPRING"] and "preload" not in keys["DAMPER"]


def test_every_parser_key_documented_and_no_extra():
    assert gen.mismatches(gen.parser_keys(), gen.field_docs()) == []


def test_mismatch_detected():
    keys = gen.parser_keys()
    docs = gen.field_docs()
    keys_more = {**keys, "SPRING": [*keys["SPRING"], "friction"]}
    assert any("SPRING.friction" in m and "missing" in m for m in gen.mismatches(keys_more, docs))
    keys_less = {**keys, "SPRING": [k for k in keys["SPRING"] if k != "preload"]}
    assert any("SPRING.preload" in m and "not accepted" in m for m in gen.mismatches(keys_less, docs))


def test_parser_accepts_the_documented_keys():
    """The tables parsed from the source are the parser's: a key outside them is refused."""
    import tubdrum

    d = tubdrum.reference_machine().to_dict()
    d["spring"][0]["preload_typo"] = 1.0
    with pytest.raises(tubdrum.ScenarioError, match="preload"):
        tubdrum.Machine.from_dict(d)


def test_generated_page_lists_every_key():
    keys = gen.parser_keys()
    page = gen.scenario_md(keys, gen.field_docs())
    for table, names in keys.items():
        prefix = gen.TABLES.get(table, ("", ""))[1]
        for k in names:
            assert f"`{prefix}{k}`" in page, (table, k)
