import math

import pytest

from hepsopt.errors import InputError
from hepsopt.vehicle import SCHEMA, load_vehicle, vehicle_from_dict, vehicle_to_toml


def test_packaged_vehicle_has_table1_values(vehicle):
    assert vehicle.mass_kg == 860.0
    assert vehicle.curb_mass_kg == 600.0
    assert vehicle.wheelbase_m == 2.391
    assert math.isclose(vehicle.front_axle_fraction * 860.0, 412.8)
    # eq (25) constants are reproduced by the hull parameters
    assert math.isclose(vehicle.hull_beam_m * vehicle.block_coefficient, 1.18048, rel_tol=1e-9)
    assert math.isclose(vehicle.hull_beam_m * vehicle.midship_coefficient, 1.701, rel_tol=1e-9)
    assert math.isclose(1.0 + vehicle.waterplane_coefficient / 2, 1.37)


def test_every_field_documented_with_unit_range_and_provenance():
    for f in SCHEMA:
        assert f.unit and f.provenance and f.doc
        assert f.low < f.high
        assert f.provenance.split()[0].rstrip(":") in {"Table", "paper", "eq.", "calibrated", "assumed", "ITTC",
                                                                 "standard"}


def test_toml_round_trip(vehicle, tmp_path):
    path = tmp_path / "v.toml"
    path.write_text(vehicle_to_toml(vehicle, "round trip"))
    again = load_vehicle(path)
    assert again.to_vector() == vehicle.to_vector()


@pytest.mark.parametrize(
    "data, message",
    [
        ({"chassis": {"mass_kg": -5.0}}, "mass_kg = -5.0 is out of range: allowed 100 to 5000 kg"),
        ({"chassis": {"mass_kg": "heavy"}}, "mass_kg must be a number"),
        ({"chassis": {"mass_kg": True}}, "mass_kg must be a number"),
        ({"chassis": {"masss_kg": 800.0}}, "unknown key 'masss_kg' in [chassis]"),
        ({"engine": {"x": 1.0}}, "unknown section [engine]"),
        ({"chassis": {"curb_mass_kg": 900.0}}, "curb_mass_kg = 900 exceeds mass_kg = 860"),
        ({"tyre": {"friction": 2.0}}, "friction = 2.0 is out of range: allowed 0.05 to 1.5"),
    ],
)
def test_bad_vehicle_input_is_one_line_naming_field_and_range(vehicle, data, message):
    with pytest.raises(InputError) as err:
        vehicle_from_dict(data, "test.toml", base=vehicle)
    assert message in str(err.value)
    assert "\n" not in str(err.value)


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[chassis\nmass_kg = 3")
    with pytest.raises(InputError, match="not valid TOML"):
        load_vehicle(bad)
    with pytest.raises(InputError, match="file not found"):
        load_vehicle(tmp_path / "none.toml")
    partial = tmp_path / "partial.toml"  # a partial file is a variant of the packaged vehicle, still validated
    partial.write_text("[chassis]\nmass_kg = 800.0\nwheelbase_m = -1.0\n")
    with pytest.raises(InputError, match="wheelbase_m"):
        load_vehicle(partial)


def test_overrides_validated(vehicle):
    assert load_vehicle(overrides={"mass_kg": 700.0}).mass_kg == 700.0
    with pytest.raises(InputError, match="unknown vehicle parameter 'mass'"):
        load_vehicle(overrides={"mass": 700.0})
    with pytest.raises(InputError, match="out of range"):
        vehicle.replace(slipway_rolling_coefficient=0.5)
