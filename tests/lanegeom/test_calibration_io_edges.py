"""Calibration YAML edge cases: empty values, duplicate keys and non-UTF-8 files are errors that
name the file, the line and the value, never a YAML or Unicode traceback."""

import pytest

from modules.lanegeom.calibration_io import CalibrationError, load_calibration, parse_calibration

HEAD = "calibration_id: c\nkind: camera\nimage_size: [640, 480]\n"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (HEAD + "camera_matrix:\n", "c.yaml:4: camera_matrix: expected numbers, got nothing"),
        (HEAD + "camera_matrix:\ndistortion: [0, 0, 0, 0]\n", "c.yaml:4: camera_matrix: expected numbers, got nothing"),
        ("calibration_id:\nkind: camera\nimage_size: [640, 480]\n", "c.yaml:1: calibration_id: expected text, got nothing"),
        ("calibration_id: c\nkind: camera\nimage_size:\n", "c.yaml:3: image_size: expected numbers, got nothing"),
        (HEAD + "residuals:\n", "c.yaml:4: residuals: expected a mapping of numbers, got nothing"),
        ("calibration_id: c\nkind: lidar\nmount:\n", "c.yaml:3: mount: expected a mapping of numbers, got nothing"),
    ],
)
def test_an_empty_value_is_named_with_its_line(text: str, message: str) -> None:
    with pytest.raises(CalibrationError) as err:
        parse_calibration(text, "c.yaml")
    assert str(err.value) == message


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (HEAD + "calibration_id: d\n", "c.yaml:4: duplicate key 'calibration_id'; first given at line 1"),
        (HEAD + "distortion: [0, 0, 0, 0]\nnotes: x\ndistortion: [0, 0, 0, 0, 0]\n",
         "c.yaml:6: duplicate key 'distortion'; first given at line 4"),
        ("calibration_id: c\nkind: lidar\nmount:\n  x: 1\n  y: 2\n  x: 3\n",
         "c.yaml:6: duplicate key 'x'; first given at line 4"),
    ],
)
def test_duplicate_keys_are_refused_at_the_second_one(text: str, message: str) -> None:
    with pytest.raises(CalibrationError) as err:
        parse_calibration(text, "c.yaml")
    assert str(err.value) == message


def test_a_file_that_is_not_utf8_is_named(tmp_path) -> None:
    path = tmp_path / "b.yaml"
    path.write_bytes(b"\xff\xfe bad")
    with pytest.raises(CalibrationError) as err:
        load_calibration(path)
    assert str(err.value).startswith(f"{path}: not UTF-8 text")


def test_a_good_file_still_loads_with_null_free_optional_fields() -> None:
    cal = parse_calibration(HEAD + "ground_from_image: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\nnotes: fine\n", "c.yaml")
    assert cal.size == (640, 480) and cal.camera_matrix is None and cal.notes == "fine"


def test_a_yaml_syntax_error_gives_its_reason_and_line() -> None:
    with pytest.raises(CalibrationError) as err:
        parse_calibration(HEAD + "notes: [unclosed\n", "c.yaml")
    assert str(err.value).startswith("c.yaml:5: not valid YAML: ")
