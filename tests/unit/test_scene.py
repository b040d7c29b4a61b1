"""The case schema: every key checked, one-line errors naming the key's path, the defaults file
and the schema agree, the Scene's read-only interface."""
import math
import re
import tomllib
import typing
from pathlib import Path

import pytest
from pydantic import BaseModel

from dem_validation.config import DemOptions
from lagrangian_model.errors import InputError
from lagrangian_model.scene import DEFAULTS_FILE, default_scene, load_case, load_defaults, scene_from_dict
from lagrangian_model.schema import case_model
from scripts.openfoam.config import OpenFOAMOptions

CASES = Path(__file__).resolve().parents[2] / "cases"


def test_defaults_are_a_valid_scene():
    scene = default_scene()
    assert scene.effect_names == ("drag", "lift", "added_mass", "gravity")
    assert scene.grain["diameter"] == pytest.approx(2.47e-3)
    assert scene.flow["roughness"] == pytest.approx(2.47e-3) and scene.flow["B"] == 8.5
    assert scene.flow["y0"] == pytest.approx(2.47e-3 * math.exp(-0.41 * 8.5))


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
    ({"flow": {"ustar": True}}, "flow.ustar"),
    ({"effects": {"names": ["drag", "foo"]}}, "effects.names[1]"),
    ({"effects": {"names": ["drag", "drag"]}}, "effects.names"),
    ({"effects": {"names": []}}, "effects.names"),
    ({"effects": {"drag": {"law": "stokes"}}}, "effects.drag.law"),
    ({"bed": {"restitution": 1.5}}, "bed.restitution"),
    ({"bed": {"model": "sand"}}, "bed.model"),
    ({"bed": {"model": "flat", "geometry": "hex"}}, "bed.model"),
    ({"integrator": {"rtol": 0.0}}, "integrator.rtol"),
    ({"integrator": {"method": "euler"}}, "integrator.method"),
    ({"integrator": {"max_steps": 1.5}}, "integrator.max_steps"),
    ({"flow": {"kind": "table", "table": "no-such.csv"}}, "flow.table"),
    ({"flow": {"kind": "lgolaw"}}, "flow.kind"),
    ({"flow": 3}, "flow"),
    ({"threshold": {"criterion": "shields"}}, "threshold.criterion"),
    ({"threshold": {"shields_critical": 0.05}}, "threshold.shields_critical"),
    ({"run": {"hops": 0}}, "run.hops"),
])
def test_bad_values_name_their_field(data, field):
    with pytest.raises(InputError) as info:
        scene_from_dict(data)
    assert info.value.field == field
    assert str(info.value).startswith(field + ": ")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("data, hint", [
    ({"grian": {}}, "did you mean 'grain'?"),
    ({"grain": {"diamter": 1e-3}}, "did you mean 'diameter'?"),
    ({"effects": {"names": ["lfit"]}}, "did you mean 'lift'?"),
    ({"effects": {"lift": {"coefficent": 0.3}}}, "did you mean 'coefficient'?"),
    ({"flow": {"kind": "lgolaw"}}, "did you mean 'loglaw'?"),
    ({"bed": {"friction_model": "coulomb-spin"}}, "did you mean 'coulomb_spin'?"),
])
def test_unknown_names_get_the_nearest_valid_one(data, hint):
    with pytest.raises(InputError, match=re.escape(hint)):
        scene_from_dict(data)


def test_unknown_top_level_section_lists_every_section():
    """the list of valid sections omitted openfoam, dem and reference."""
    with pytest.raises(InputError) as info:
        scene_from_dict({"bogus": {}})
    for name in ("grain", "fluid", "flow", "initial", "effects", "bed", "integrator", "threshold", "run",
                 "reference", "openfoam", "dem"):
        assert name in str(info.value)


def test_unknown_effect_lists_the_valid_ones():
    with pytest.raises(InputError, match="valid: drag, lift, added_mass, gravity, fluid_acceleration"):
        scene_from_dict({"effects": {"names": ["foo"]}})


def test_a_long_unknown_name_is_truncated():
    """a 10 kB unknown effect name was echoed in full."""
    with pytest.raises(InputError) as info:
        scene_from_dict({"effects": {"names": ["x" * 10_000]}})
    assert len(str(info.value)) < 400 and "10002 characters" in str(info.value)


@pytest.mark.parametrize("data, field", [
    ({"lift": {"coefficient": 0.0}}, None),                    # 0 is meaningful
    ({"bed": {"friction": 0.0}}, None),
    ({"bed": {"contact_height_D": 1e-9}}, "bed.contact_height_D"),
    ({"particle_collisions": {"mean_free_time": 1e300}}, "effects.particle_collisions.mean_free_time"),
])
def test_zero_is_allowed_where_it_means_something_and_absurd_values_are_not(data, field):
    table = {"effects": data} if "lift" in data or "particle_collisions" in data else data
    if field is None:
        scene_from_dict(table)
        return
    with pytest.raises(InputError) as info:
        scene_from_dict(table)
    assert info.value.field == field


@pytest.mark.parametrize("data, field, words", [
    # a 10 um grain under a 1.235 mm roughness sits below y0
    ({"grain": {"diameter": 1e-5}, "flow": {"roughness": 1.235e-3}}, "flow.roughness", "below 0.25 D"),
    ({"flow": {"roughness": 0.2}}, "flow.roughness", "below the depth"),
    ({"flow": {"roughness": 1e-308}}, "flow.roughness", "[1e-06, 1] m"),
    ({"flow": {"roughness": 1e-3, "roughness_D": 0.5}}, "flow.roughness", "give one roughness"),
    ({"flow": {"roughness_ke_D": 0.5, "roughness_D": 0.5}}, "flow.roughness_D", "give one roughness"),
    ({"flow": {"roughness_D": 0.5, "B": 5.3}}, "flow.B", "mismatched pair"),
    ({"flow": {"roughness_ke_D": 0.5, "B": 8.5}}, "flow.B", "mismatched pair"),
    ({"flow": {"depth": 4e-3}}, "flow.depth", "2 grain diameters"),
    ({"initial": {"height_D": 40.0}}, "initial.height_D", "water surface"),
    ({"initial": {"height_D": 0.01}}, "initial.height_D", "log-law origin"),
    # a start below the bed moving down is an input mistake (no compilation first)
    ({"initial": {"height_D": 0.4, "v_ustar": -1.0}}, "initial.height_D", "inside the bed"),
    # --dt 1e-308 blamed integrator.dt_min
    ({"integrator": {"dt": 1e-308}}, "integrator.dt", "[1e-10, 0.1] s"),
    ({"integrator": {"dt_min": 1e-3}}, "integrator.dt_min", "below integrator.dt"),
])
def test_impossible_scenes_are_refused(data, field, words):
    with pytest.raises(InputError) as info:
        scene_from_dict(data)
    assert info.value.field == field and words in str(info.value)


def test_a_launch_from_below_the_contact_height_moving_up_is_allowed():
    """initial.height_D is also the resting height of a deposited grain in its pocket (the
    re-entrainment launch, bed_exchange), which lies below the crest contact height; ``hop``
    flags such a launch that falls back (tests/unit/test_hop_events.py)."""
    scene = scene_from_dict({"initial": {"height_D": 0.3, "v_ustar": 0.05}})
    assert scene.initial["height_D"] == 0.3


def test_reference_entries_are_checked():
    ok = {"hops.length_D.mean": {"value": 16.5, "factor": 2.0, "source": "Sklar & Dietrich (2004)"}}
    assert scene_from_dict({"reference": ok}).reference["hops.length_D.mean"]["origin"] == "published"
    for bad, field in [({"value": 1.0, "source": "x"}, "reference.hops.length_D.mean"),
                       ({"value": 1.0, "factor": 2.0}, "reference.hops.length_D.mean.source"),
                       ({"value": 1.0, "factor": 2.0, "source": "x", "origin": "guess"},
                        "reference.hops.length_D.mean.origin")]:
        with pytest.raises(InputError) as info:
            scene_from_dict({"reference": {"hops.length_D.mean": bad}})
        assert info.value.field == field


@pytest.mark.parametrize("content, words", [
    (b"[grain\ndiameter = 1", "not valid TOML"),
    (b"\xff\xfe\x00garbage", "not UTF-8"),
    (b"\xef\xbb\xbf[grain]\ndiameter = 2e-3\n", "byte-order mark"),
    (b"a = " + b"[" * 5000 + b"]" * 5000, "nested too deeply"),
    (b"", None),
])
def test_case_file_errors(tmp_path, content, words):
    (tmp_path / "case.toml").write_bytes(content)
    if words is None:
        assert load_case(tmp_path).effect_names == default_scene().effect_names
        return
    with pytest.raises(InputError, match=words):
        load_case(tmp_path)


def test_missing_case_files(tmp_path):
    with pytest.raises(InputError, match="no case file"):
        load_case(tmp_path / "missing")
    with pytest.raises(InputError, match="no case file"):
        load_case(tmp_path)


def test_an_unreadable_case_file_is_one_line(tmp_path, monkeypatch):
    """PermissionError (root reads anything, so the read is made to fail)."""
    (tmp_path / "case.toml").write_text("[grain]\n")

    def denied(self):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(Path, "read_bytes", denied)
    with pytest.raises(InputError, match="cannot read .*Permission denied"):
        load_case(tmp_path)


def test_replace_keeps_validation_and_alternatives():
    scene = load_case(CASES / "lee_hsu_run4")
    assert scene.replace({"flow": {"ustar": 0.05}}).flow["ustar"] == 0.05
    with pytest.raises(InputError):
        scene.replace({"flow": {"ustar": -0.05}})
    # --roughness on a case giving roughness_D replaces it; --diameter alone keeps k in D
    assert scene.replace({"flow": {"roughness": 1e-3}}).flow["roughness"] == 1e-3
    bigger = scene.replace({"grain": {"diameter": 5e-3}})
    assert bigger.flow["roughness"] == pytest.approx(2.5e-3) and bigger.flow["roughness_D"] == 0.5
    # a bed model switch drops the other model's defaults
    assert "geometry" not in scene.replace({"bed": {"model": "flat"}}).bed
    assert load_defaults()["flow"]["B"] == 8.5


def test_scene_is_read_only():
    scene = default_scene()
    with pytest.raises(TypeError):
        scene.grain["diameter"] = 1.0
    with pytest.raises(AttributeError):
        scene.grain = {}


def test_scene_pickles_for_worker_processes():
    import pickle
    from scripts.scene_options import load_scene
    scene = load_scene(CASES / "dem_saltation")
    again = pickle.loads(pickle.dumps(scene))
    assert again.to_dict() == scene.to_dict() and again.dem["saltation"]["grains"] == 10


def test_no_global_validator_hook():
    """the scene <-> effects setter hook is gone."""
    import lagrangian_model.scene as scene_module
    assert not hasattr(scene_module, "set_effect_names_validator")


# ----------------------------------------------------------------- defaults.toml == schema
def _options_models(model, prefix=""):
    """(dotted table path, model) of every Options table in the schema, tagged variants included."""
    out = [(prefix, model)]
    for name, info in model.model_fields.items():
        for sub in _field_models(info):
            out += _options_models(sub, f"{prefix}.{name}" if prefix else name)
    return out


def _field_models(info):
    args = typing.get_args(info.annotation)
    candidates = [info.annotation, *args] + [a for arg in args for a in typing.get_args(arg)]
    return [c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)]


def _commented_keys(text: str) -> dict[str, set]:
    """Keys documented as '# key = ...' alternatives/required keys, by table."""
    table, out = "", {}
    for line in text.splitlines():
        head = re.match(r"^\[([\w.]+)\]", line)
        if head:
            table = head.group(1)
        alt = re.match(r"^#\s+(\w+) = ", line)
        if alt:
            out.setdefault(table, set()).add(alt.group(1))
    return out


def test_defaults_file_and_schema_agree_both_ways():
    model = case_model(openfoam=OpenFOAMOptions, dem=DemOptions)
    text = DEFAULTS_FILE.read_text()
    defaults, commented = tomllib.loads(text), _commented_keys(text)
    tables: dict[str, dict] = {}
    for path, sub in _options_models(model):
        if path and path not in ("reference",):
            fields = tables.setdefault(path, {})
            for name, info in sub.model_fields.items():
                if not _field_models(info):
                    fields.setdefault(name, []).append(info)
    for path, fields in tables.items():
        node = defaults
        for part in path.split("."):
            node = node[part]
        listed = {k for k, v in node.items() if not isinstance(v, dict)}
        assert listed | commented.get(path, set()) == set(fields), path
        for name, infos in fields.items():
            for info in infos:
                if info.is_required() or info.default is None:
                    assert name in commented.get(path, set()), f"{path}.{name}: no default, document it as '# {name} ='"
                elif typing.get_origin(info.annotation) is typing.Literal:
                    assert node[name] in [i.default for i in infos], f"{path}.{name}: no variant is the default"
                elif name in node:
                    default = info.default
                    value = node[name]
                    assert (list(default) if isinstance(default, (list, tuple)) else default) == value, \
                        f"{path}.{name}: schema {default!r} != defaults.toml {value!r}"


def test_every_default_has_a_documenting_comment():
    for line in DEFAULTS_FILE.read_text().splitlines():
        if "=" in line and not line.lstrip().startswith("#"):
            assert "#" in line, f"undocumented default: {line}"


@pytest.mark.parametrize("case", sorted(p.name for p in CASES.iterdir() if (p / "case.toml").is_file()))
def test_every_shipped_case_validates_with_every_table(case):
    from scripts.scene_options import load_scene
    scene = load_scene(CASES / case)
    assert scene.reference, f"{case} has no [reference] numbers"
    for name, entry in scene.reference.items():
        assert entry["source"]


def test_the_catalogue_has_the_cases_of_issue_8():
    names = {p.name for p in CASES.iterdir()}
    assert {"lee_hsu_run4", "lee_hsu_1p36mm", "fine_sand_0p2mm", "gravel_15mm", "steep_slope_0p05",
            "near_threshold", "lee_hsu_run4_openfoam"} <= names
    near = load_case(CASES / "near_threshold")
    from lagrangian_model.threshold import transport_stage
    assert transport_stage(near)["ustar_ratio"] == pytest.approx(1.2, abs=0.01)
    assert load_case(CASES / "steep_slope_0p05").flow["slope"] == 0.05
