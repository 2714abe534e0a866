"""docs/case-files-reference.md is what f4bif.io.schema_doc generates from the schema; its examples validate."""

import pathlib

import yaml

from f4bif.io.schema import Context
from f4bif.io.schema_doc import EXAMPLES, MEANINGS, PROGRAM_EXAMPLES, reference, rows, sections
from f4bif.io.schema_simulate import PROGRAM, PROGRAM_KINDS

ROOT = pathlib.Path(__file__).resolve().parents[1]
REGENERATE = "python -m f4bif.io.schema_doc > docs/case-files-reference.md"


def test_reference_file_is_generated_from_the_schema():
    on_disk = (ROOT / "docs" / "case-files-reference.md").read_text()
    assert on_disk == reference(), f"docs/case-files-reference.md is out of date: run `{REGENERATE}`"


def test_every_key_is_documented_and_no_meaning_is_stale():
    keys = {r[0]: r for name, spec in sections().items() for r in rows(spec, name)}
    assert "continuation.max_steps" in keys and "simulate.programs[].ramp.t0" in keys
    assert not [k for k, r in keys.items() if not r[5]], "keys without a meaning (give the spec a doc)"
    assert not set(MEANINGS) - set(keys), "MEANINGS names keys the schema does not have"
    assert keys["continuation.max_steps"][2] == "`500`" and keys["simulate.t_end"][3] == "s"


def test_every_section_and_programme_type_has_a_valid_example(tmp_path):
    (tmp_path / "results").mkdir()
    for f in ("fig1_baseline.h5", "fig7_tailor_schedule.csv", "fig10_scheduled_all.h5"):
        (tmp_path / "results" / f).write_text("")
    ctx = Context(file="example.yaml", base_dir=str(tmp_path))
    specs = sections()
    assert set(EXAMPLES) == set(specs)
    for name, text in EXAMPLES.items():
        data = yaml.safe_load(text)
        assert list(data) == [name]
        specs[name].validate(data[name], name, ctx)
    assert set(PROGRAM_EXAMPLES) == set(PROGRAM_KINDS)
    for kind, text in PROGRAM_EXAMPLES.items():
        (item,) = yaml.safe_load(text)
        assert kind in PROGRAM.validate(item, "simulate.programs[0]", ctx)
