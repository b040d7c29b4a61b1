"""integrator.accuracy: the cheapest integrator and rtol within accuracy x the ensemble's SE."""
import pytest

from lagrangian_model.errors import InputError
from lagrangian_model.integrators.accuracy import choose, select
from lagrangian_model.model import SaltationModel
from scripts.scene_options import SEED_CASE, load_scene

POINTS = [
    {"method": "dopri5", "rtol": 1e-3, "error": 1e-4, "rhs_per_hop": 90.0},
    {"method": "dopri5", "rtol": 1e-5, "error": 1e-6, "rhs_per_hop": 140.0},
    {"method": "rosenbrock", "rtol": 1e-3, "error": 3e-6, "rhs_per_hop": 120.0},
    {"method": "rosenbrock", "rtol": 1e-2, "error": None, "rhs_per_hop": None},
]


def test_the_cheapest_point_within_the_target_is_chosen():
    assert choose(POINTS, 1e-3)["rhs_per_hop"] == 90.0
    assert choose(POINTS, 1e-5)["method"] == "rosenbrock"
    assert choose(POINTS, 1e-5, method="dopri5")["rtol"] == 1e-5
    assert choose(POINTS, 1e-7) is None


def test_an_explicit_rtol_wins():
    scene = load_scene(SEED_CASE).replace({"integrator": {"rtol": 1e-7}})
    choice = select(SaltationModel(scene), 32, 200, 1)
    assert (choice["method"], choice["rtol"], choice["chosen_by"]) == ("dopri5", 1e-7, "integrator.rtol")


def test_the_choice_meets_its_target_and_an_unreachable_one_is_refused():
    model = SaltationModel(load_scene(SEED_CASE).replace({"integrator": {"method": "dopri5"}}))
    choice = select(model, 32, 200, 1)
    assert choice["chosen_by"] == "integrator.accuracy"
    assert choice["error"] <= choice["target_error"] == pytest.approx(0.1 * choice["relative_se"])
    assert 1e-3 < choice["relative_se"] < 0.05
    strict = SaltationModel(model.scene.replace({"integrator": {"accuracy": 1e-9}}))
    with pytest.raises(InputError, match="integrator.accuracy.*not reachable.*smallest hop-length error"):
        select(strict, 32, 200, 1)


def test_a_model_step_rebuild_reuses_the_stored_pilot_and_makes_the_same_choice(tmp_path, monkeypatch):
    """The measurements are a run-store entry keyed on the scene: a second build of the model
    ensemble (its entry gone) and one of another size measure nothing again."""
    import json
    import math

    from lagrangian_model.integrators import accuracy
    from scripts.workflow import model_step

    monkeypatch.setenv("SALTATION_RUNS", str(tmp_path / "runs"))
    calls = {"pilot": 0, "measure": 0}

    def counted(name):
        real = getattr(accuracy, name)

        def call(*a, **k):
            calls[name] += 1
            return real(*a, **k)
        return call

    for name in calls:
        monkeypatch.setattr(accuracy, name, counted(name))
    scene = load_scene(SEED_CASE).replace({"run": {"grains": 2, "hops": 4, "threads": 1}})
    choices = []
    for i, hops in enumerate((4, 4, 16)):
        work = tmp_path / f"build-{i}"
        work.mkdir()
        model_step._build(scene.replace({"run": {"hops": hops}}), None, lambda *a: None, work)
        choices.append(json.loads((work / "ensemble.json").read_text())["statistics"]["integrator"])
    assert calls == {"pilot": 1, "measure": 1}
    assert choices[1] == choices[0] and choices[0]["chosen_by"] == "integrator.accuracy"
    # the longer run's target is the same pilot's, scaled by sqrt(pilot hops / run hops)
    assert choices[2]["relative_se"] == pytest.approx(choices[0]["relative_se"] * math.sqrt(4 / 16), rel=1e-12)
