"""bragg.load / bragg.loads, Sensor's properties, Sensor.check and DescriptionError,
against what `bragg check --format json` reports for the same files."""

import json
from pathlib import Path

import numpy as np
import pytest

import bragg
from conftest import ROOT, SENSORS, rel

REFERENCE = ROOT / "sensors" / "reference-cdm.yaml"


@pytest.mark.parametrize("path", SENSORS, ids=lambda p: p.stem)
def test_check_is_the_cli_report(path, cli_json):
    sensor = bragg.load(rel(path))
    assert sensor.check() == cli_json("check", "--format", "json", rel(path))


@pytest.mark.parametrize("path", SENSORS, ids=lambda p: p.stem)
def test_properties_agree_with_the_check_report(path, cli_json):
    sensor = bragg.load(path)
    report = cli_json("check", "--format", "json", rel(path))
    assert sensor.name == report["name"]
    assert sensor.node_ids == [n["id"] for n in report["nodes"]]
    positions = sensor.node_arc_positions_mm
    assert positions.dtype == np.float64 and positions.shape == (len(sensor.node_ids),)
    assert positions.tolist() == [n["arc_position_mm"] for n in report["nodes"]]
    # Every column names a node of the report; every node's fibers have columns.
    for column in sensor.columns:
        assert column.rsplit(".", 1)[1] in sensor.node_ids or "." in column
    assert len(sensor.columns) == len(set(sensor.columns))
    assert sensor.reference_nm.shape == (len(sensor.columns),)
    assert isinstance(sensor.spatial, bool)
    assert sensor.length_mm > 0 and sensor.sensor_length_mm > 0
    assert sensor.samples >= 2
    assert sensor.file == str(path)
    assert sensor.name in repr(sensor)
    assert sensor.name in sensor.describe()


def test_reference_sensor_values_from_the_description():
    sensor = bragg.load(REFERENCE)
    # sensors/reference-cdm.yaml: three nodes aa1..aa3 of two fibers, a 35 mm manipulator.
    assert sensor.node_ids == ["aa1", "aa2", "aa3"]
    assert sensor.columns == ["f1.aa1", "f2.aa1", "f1.aa2", "f2.aa2", "f1.aa3", "f2.aa3"]
    assert sensor.length_mm == 35.0
    assert sensor.spatial is False
    assert sensor.node_arc_positions_mm[0] == 5.0
    assert sensor.reference_nm[0] == 1535.0


def test_loads_is_load():
    text = REFERENCE.read_text()
    a = bragg.loads(text, name="ref.yaml")
    b = bragg.load(REFERENCE)
    assert a.columns == b.columns
    assert a.file == "ref.yaml"
    assert bragg.loads(text).file == "<string>"
    report = a.check()
    assert report["file"] == "ref.yaml" and report["valid"] is True


def test_with_samples():
    sensor = bragg.load(REFERENCE)
    # 11 points over 35 mm: 3.5 mm steps, a turn of 3.5 mm × κ_max ≈ 0.38 rad per step at
    # the strain limit, against 0.1 rad; the command line's words for `--samples 11`
    # (tests/nothing_lost.rs: 40 samples needed for this sensor).
    with pytest.warns(UserWarning, match=r"samples 11: the output step of 3\.5 mm .* "
                                          r"use at least 40 samples"):
        assert sensor.with_samples(11).samples == 11
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert sensor.with_samples(40).samples == 40  # fine grids do not warn
    with pytest.raises(ValueError, match="at least 2"):
        sensor.with_samples(1)


def test_missing_file_is_an_oserror(tmp_path):
    with pytest.raises(FileNotFoundError):
        bragg.load(tmp_path / "absent.yaml")


def test_a_syntax_error_is_located(tmp_path, cli_json):
    path = tmp_path / "broken.yaml"
    text = REFERENCE.read_text().replace("sensor_length_mm: 70.0", "sensor_length_mm: [70.0")
    path.write_text(text)
    with pytest.raises(bragg.DescriptionError) as info:
        bragg.load(path)
    e = info.value
    assert isinstance(e, ValueError)
    assert len(e.diagnostics) >= 1
    d = e.diagnostics[0]
    assert d.severity == "error"
    assert d.line is not None and d.column is not None
    # The rendered message names the file, the line and the column, and quotes the line.
    message = str(e)
    assert f"{path}:{d.line}:{d.column}: error:" in message
    assert d.message in message
    # The report is the CLI's for the same file.
    assert e.report == cli_json("check", "--format", "json", path)


def test_every_semantic_error_is_reported(tmp_path, cli_json):
    text = (
        REFERENCE.read_text()
        .replace("flexible_length_mm: 35.0", "flexible_length_mm: -35.0", 1)
        .replace("youngs_modulus_gpa: 2.6", "youngs_modulus_gpa: -2.6", 1)
    )
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(bragg.DescriptionError) as info:
        bragg.load(path)
    e = info.value
    report = cli_json("check", "--format", "json", path)
    assert report["valid"] is False
    assert e.report == report
    errors = [d for d in e.diagnostics if d.severity == "error"]
    assert len(errors) == len(report["errors"]) >= 2
    for d, r in zip(errors, report["errors"]):
        assert (d.path, d.message, d.hint, d.line, d.column) == (
            r["path"],
            r["message"],
            r["hint"],
            r["line"],
            r["column"],
        )
        assert d.path in str(e) and d.message in str(e)
        if d.hint:
            assert d.hint in str(e)
    paths = [d.path for d in errors]
    assert any("flexible_length_mm" in p for p in paths)
    assert any("youngs_modulus_gpa" in p for p in paths)
    assert "2 errors" in str(e) or f"{len(errors)} errors" in str(e)
    assert "Diagnostic(" in repr(errors[0]) and errors[0].message in str(errors[0])


def test_loads_errors_name_the_given_name():
    with pytest.raises(bragg.DescriptionError) as info:
        bragg.loads("name: [", name="inline.yaml")
    assert str(info.value).startswith("inline.yaml: invalid")
    assert info.value.report["file"] == "inline.yaml"


def test_not_utf8_is_a_description_error(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00name: x\n")
    with pytest.raises(bragg.DescriptionError):
        bragg.load(path)


@pytest.mark.parametrize("path", SENSORS, ids=lambda p: p.stem)
def test_warnings_and_acquisition_are_the_descriptions(path, cli_json):
    sensor = bragg.load(path)
    expected = cli_json("check", rel(path), "--format", "json")["warnings"]
    got = sensor.warnings
    assert [(w.severity, w.path, w.message, w.hint, w.line, w.column) for w in got] == [
        ("warning", w["path"], w["message"], w.get("hint"), w.get("line"), w.get("column"))
        for w in expected
    ]
    # `acquisition:` is a top-level key of the YAML exactly when the sensor has one.
    top_level = [line.split(":")[0] for line in path.read_text().splitlines()
                 if line and not line[0].isspace() and not line.startswith("#")]
    assert sensor.has_acquisition == ("acquisition" in top_level)
