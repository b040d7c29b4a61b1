"""Scene validation: every field checked, messages name the field and the allowed range."""
import math

import pytest

from lagrangian_model.errors import InputError
from lagrangian_model.scene import default_scene, load_case, load_defaults, scene_from_dict


def test_defaults_are_a_valid_scene():
    scene = default_scene()
    assert scene.effect_names == ("drag", "lift", "added_mass", "gravity")
    assert scene.grain["diameter"] == pytest.approx(2.47e-3)


@pytest.mark.parametrize("data, field", [
    ({"grain": {"diameter": -1.0}}, "grain.diameter"),
    ({"grain": {"diameter": 0.0}}, "grain.diameter"),
    ({"grain": {"density": 900.0}}, "grain.density"),
    ({"flow": {"ustar": 0.0}}, "flow.ustar"),
    ({"flow": {"roughness": -1e-3}}, "flow.roughness"),
    ({"flow": {"slope": 0.25}}, "flow.slope"),
    ({"flow": {"slope": -0.01}}, "flow.slope"),
    ({"flow": {"ustar": math.nan}}, "flow.ustar"),
    ({"flow": {"depth": math.inf}}, "flow.depth"),
    ({"grain": {"diamter": 1e-3}}, "grain.diamter"),
    ({"grian": {}}, "grian"),
    ({"flow": {"ustar": "fast"}}, "flow.ustar"),
    ({"effects": {"names": ["drag", "foo"]}}, "effects.names"),
    ({"effects": {"names": ["drag", "drag"]}}, "effects.names"),
    ({"effects": {"drag": {"law": "stokes"}}}, "effects.drag.law"),
    ({"bed": {"restitution": 1.5}}, "bed.restitution"),
    ({"integrator": {"rtol": 0.0}}, "integrator.rtol"),
    ({"flow": {"kind": "table"}}, "flow.table"),
])
def test_bad_values_name_their_field(data, field):
    with pytest.raises(InputError) as info:
        scene = scene_from_dict(data)
        # the drag law is checked when the effect is built
        from lagrangian_model.model import SaltationModel
        SaltationModel(scene)
    assert info.value.field == field
    assert str(info.value).startswith(field)


def test_unknown_effect_lists_the_valid_ones():
    with pytest.raises(InputError, match="valid: added_mass, drag, fluid_acceleration, gravity, lift"):
        scene_from_dict({"effects": {"names": ["foo"]}})


def test_every_default_has_a_documenting_comment():
    text = open(__import__("lagrangian_model.scene", fromlist=["x"]).DEFAULTS_FILE).read()
    for line in text.splitlines():
        if "=" in line and not line.lstrip().startswith("#"):
            assert "#" in line, f"undocumented default: {line}"


def test_case_file_errors(tmp_path):
    bad = tmp_path / "case.toml"
    bad.write_text("[grain\ndiameter = 1")
    with pytest.raises(InputError, match="not valid TOML"):
        load_case(tmp_path)
    with pytest.raises(InputError, match="no case file"):
        load_case(tmp_path / "missing")


def test_replace_keeps_validation():
    scene = default_scene()
    assert scene.replace({"flow": {"ustar": 0.05}}).flow["ustar"] == 0.05
    with pytest.raises(InputError):
        scene.replace({"flow": {"ustar": -0.05}})
    assert load_defaults()["flow"]["ustar"] == 0.075
