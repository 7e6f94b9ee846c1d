import pytest

from wakeml import Scene
from wakeml.errors import ParameterError
from wakeml.ships import SHIPS


def test_defaults_are_valid_and_floats():
    scene = Scene()
    assert scene.ship == "none" and isinstance(scene.wind_speed, float)


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("wind_speed", 50.0, "scene.wind_speed = 50.0 m/s is outside its valid range [1, 20] m/s"),
        ("wind_speed", 0.2, "[1, 20]"),
        ("incidence", 5.0, "scene.incidence = 5.0 deg is outside its valid range [15, 60] deg"),
        ("wind_dir", -10.0, "[0, 360]"),
        ("heading", 400.0, "scene.heading"),
        ("ship_speed", -1.0, "scene.ship_speed"),
        ("wind_speed", float("nan"), "outside its valid range"),
        ("wind_speed", "fast", "is not a number"),
    ],
)
def test_out_of_range_values_name_parameter_value_and_range(key, value, fragment):
    with pytest.raises(ParameterError) as error:
        Scene(**{key: value})
    assert fragment in str(error.value)


def test_ship_and_seed_are_checked():
    with pytest.raises(ParameterError, match=r"scene\.ship = 'titanic' is not one of: none, cargo_i"):
        Scene(ship="titanic")
    with pytest.raises(ParameterError, match=r"scene\.seed"):
        Scene(seed=1.5)
    with pytest.raises(ParameterError, match=r"scene\.seed"):
        Scene(seed=-1)


def test_from_mapping_rejects_unknown_keys():
    with pytest.raises(ParameterError, match="unknown scene key"):
        Scene.from_mapping({"wind": 3})


def test_table_one():
    assert len(SHIPS) == 10
    assert [s.label for s in SHIPS.values()] == list(range(10))
    cargo = SHIPS["cargo_ii"]
    assert (cargo.length, cargo.beam, cargo.draft) == (366.0, 51.0, 13.6)
    assert SHIPS["hsc_ii"].speeds == (5.0, 8.0, 11.0, 14.0, 17.0, 20.0)
    for ship in SHIPS.values():
        steps = [b - a for a, b in zip(ship.speeds, ship.speeds[1:], strict=False)]
        assert ship.speeds[0] == 5.0 and max(steps) - min(steps) < 1e-9
