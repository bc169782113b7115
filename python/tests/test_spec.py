"""Spec: loading, building, changing; its errors as the command line states them."""

import pytest

import flapsweep as fs
from conftest import EXAMPLES, SMALL, cli_error


def test_load_from_toml_and_from_dict_agree(small):
    a = fs.Spec.load(small)
    b = fs.Spec.from_toml(SMALL)
    c = fs.Spec.from_dict({
        "wing": {"preset": "robofly"},
        "fluid": {"density_kg_m3": 880.0, "kinematic_viscosity_m2_s": 1.2e-4},
        "kinematics": {"family": "berman-wang", "frequency_hz": 0.168,
                       "stroke_amplitude_deg": [90, 120, 160],
                       "alpha_mid_deg": {"from": 20, "to": 65, "steps": 4}},
        "model": {"axis": {"from": 0.0, "to": 0.5, "steps": 5}},
        "resolution": {"time_samples": 32, "blade_elements": 8},
    })
    assert a.combinations == b.combinations == c.combinations == 60
    assert [x.name for x in a.axes] == ["stroke_amplitude_deg", "alpha_mid_deg", "axis"]
    assert [x.values for x in a.axes] == [x.values for x in c.axes]
    assert str(a) == SMALL
    assert fs.Spec.hover_map().combinations == 1_370_250


def test_with_changes_a_copy():
    spec = fs.Spec.from_toml(SMALL)
    one = spec.with_(stroke_amplitude_deg=120, alpha_mid_deg=45, axis=0.25)
    assert one.combinations == 1 and spec.combinations == 60
    wide = spec.with_(stroke_amplitude_deg={"from": 60, "to": 180, "steps": 25})
    assert wide.combinations == 25 * 4 * 5
    assert wide.axes[0].values[0] == 60 and wide.axes[0].values[-1] == 180
    mfi = spec.with_({"wing.preset": "mfi"})
    assert 'preset = "mfi"' in str(mfi)
    with pytest.raises(fs.RequestError, match="preset"):
        spec.with_(preset="mfi")  # in [wing] and [kinematics]: ambiguous


def test_spec_error_has_place_and_cli_message(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[kinematics]\nfrequncy_hz = 1.0\n")
    with pytest.raises(fs.SpecError) as e:
        fs.Spec.load(bad)
    assert (e.value.path, e.value.line, e.value.column) == (str(bad), 2, 1)
    assert e.value.key == "kinematics.frequncy_hz"
    assert str(e.value) == cli_error("trace", bad, "--out", tmp_path / "t.csv")
    assert isinstance(e.value, fs.FlapsweepError)


def test_out_of_range_value_names_the_key(tmp_path):
    with pytest.raises(fs.SpecError) as e:
        fs.Spec.from_toml(SMALL).with_(blade_elements=2.5)
    assert e.value.key == "resolution.blade_elements"
    assert "whole number from 1 to 1024" in str(e.value)


def test_relative_csv_resolves_against_the_spec_folder(tmp_path):
    folder = tmp_path / "w"
    folder.mkdir()
    (folder / "chord.csv").write_text("r_mm,chord_mm\n0,10\n25,20\n50,10\n")
    (folder / "s.toml").write_text('[wing]\ncsv = "chord.csv"\n')
    assert fs.Spec.load(folder / "s.toml").combinations == 1
    with pytest.raises(fs.SpecError, match="chord.csv"):
        fs.Spec.from_toml('[wing]\ncsv = "chord.csv"\n')  # against the working directory


def test_examples_load():
    for path in sorted(EXAMPLES.glob("*.toml")):
        assert fs.Spec.load(path).combinations >= 1, path
