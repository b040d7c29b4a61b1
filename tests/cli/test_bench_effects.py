"""``saltation bench effects``: a tiny run writes its table, JSON and plot under the output
contract, with one row per scene and effect set; requested effects not in the registry are
marked "not available"; bad options are refused before any work."""
import csv
import json

import pytest

from lagrangian_model.effects import EFFECTS
from scripts.bench import effects
from scripts.cli import main


# Every row of a scene is a program of its own (its effects, bed and integrator) compiled once,
# 15-40 s each on a cold cache: the tiny run takes the two scenes that share the dopri5 programs
# and leaves out the fine sand's exponential integrator (7 more programs that nothing else uses).
TINY_SCENES = ("lee_hsu_run4", "gravel_15mm")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(effects, "SCENES", TINY_SCENES)
        code = main(["bench", "effects", "--grains", "4", "--hops", "4", "--quiet", "--json", "--out", str(out)])
    return code, out / "effects"


@pytest.mark.slow
def test_tiny_run_writes_the_rows_of_every_scene(tiny_run, capsys):
    code, out = tiny_run
    assert code == 0
    assert {p.name for p in out.iterdir()} >= {"effects.csv", "effects.json", "effects.png", "provenance.json",
                                               ".saltation-result"}
    result = json.loads((out / "effects.json").read_text())
    default = ("drag", "lift", "added_mass", "gravity")
    optional = [e for e in EFFECTS if e not in default]
    optional += [e for e in effects.REQUESTED if e not in optional]
    labels = ["default", *(f"+{e}" for e in optional), "all"]
    assert [s["scene"] for s in result["scenes"]] == list(TINY_SCENES)
    with open(out / "effects.csv") as f:
        lines = list(csv.DictReader(f))
    assert len(lines) == len(TINY_SCENES) * len(labels)
    for s in result["scenes"]:
        assert [r["row"] for r in s["rows"]] == labels
        base = s["rows"][0]
        assert base["hops"] > 0 and base["cost_factor"] == 1.0
        for r in s["rows"]:
            name = r["row"][1:]
            line = next(x for x in lines if x["scene"] == s["scene"] and x["row"] == r["row"])
            if r["row"].startswith("+") and name not in EFFECTS:
                assert not r["available"] and line["available"] == "not available" and line["hops"] == ""
                assert name in result["not_available"]
                continue
            assert r["available"] and r["effects"][:4] == list(default)
            if "failed" in r:       # a combination the integrator cannot finish (e.g. a chattering force)
                assert r is not base and line["available"] == f"failed: {r['failed']}" and r["failed"]
                continue
            assert line["available"] == "yes"
            for q in effects.QUANTITIES:
                assert r[q]["mean"] > 0 and r[q]["se"] >= 0 and r[q]["se_from"] == "grain_means"
                if r is not base:
                    rc = r["relative_change"][q]
                    assert rc["value"] == pytest.approx(r[q]["mean"] / base[q]["mean"] - 1)
                    assert rc["se"] >= 0
            assert r["cost_factor"] > 0
        assert sum("relative_change" in r for r in s["rows"][1:]) >= 1
        every = s["rows"][-1]["effects"]
        assert every == [*default, *(e for e in optional if e in EFFECTS)]


def test_rows_of_unregistered_effects_are_not_available():
    rows = effects.row_sets(("drag", "gravity"), ["drag", "gravity", "lift"])
    assert rows[0] == ("default", ("drag", "gravity"), True)
    assert ("+lift", ("drag", "gravity", "lift"), True) in rows
    assert ("+basset", ("drag", "gravity", "basset"), False) in rows
    assert rows[-1] == ("all", ("drag", "gravity", "lift"), True)
    assert effects.row_sets(("drag",), ["drag"])[-1] == ("all", ("drag",), False)


def test_the_standard_error_is_the_one_pooling_of_the_hop_quantities():
    """Grains as replicates: for grain means m_g of n_g hops, SE^2 = sum n_g (m_g - m)^2 / ((G - 1) N)."""
    import numpy as np

    from lagrangian_model.compiled_sequences import G_COUNT, G_MEAN, N_QUANTITIES, grain_moments
    from lagrangian_model.hop_quantities import SE_FROM_GRAINS
    grains = np.zeros((3, G_MEAN + 2 * N_QUANTITIES))
    grains[:, G_COUNT] = [1, 3, 0]          # the third grain never hopped: left out
    grains[:, G_MEAN] = [0.0, 4.0, 99.0]
    length = effects.row_statistics(grain_moments(grains))["length_D"]
    # m = 3; sum n_g (m_g - m)^2 = 9 + 3 = 12; SE^2 = 12 / (1 * 4) = 3
    assert length == {"mean": pytest.approx(3.0), "se": pytest.approx(3.0 ** 0.5), "se_from": SE_FROM_GRAINS}
    value, err = effects.relative_change(3.0, 0.3, 2.0, 0.2)
    assert value == pytest.approx(0.5) and err == pytest.approx(1.5 * (0.1 ** 2 + 0.1 ** 2) ** 0.5)


@pytest.mark.parametrize("argv, field", [
    (["--grains", "1"], "--grains"),
    (["--hops", "0"], "--hops"),
    (["--case", "cases/lee_hsu_run4"], "--case"),
    (["--effects", "drag,gravity"], "--effects"),
])
def test_bad_options_are_refused_before_any_work(capsys, tmp_path, argv, field):
    code = main(["bench", "effects", *argv, "--out", str(tmp_path / "b")])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and field in err and err.count("\n") == 1
    assert not (tmp_path / "b").exists()


def test_a_user_directory_in_the_way_is_not_overwritten(capsys, tmp_path):
    mine = tmp_path / "b" / "effects"
    mine.mkdir(parents=True)
    (mine / "notes.txt").write_text("mine")
    code = main(["bench", "effects", "--grains", "2", "--hops", "1", "--out", str(tmp_path / "b")])
    _, err = capsys.readouterr()
    assert code == 2 and "--out" in err
    assert (mine / "notes.txt").read_text() == "mine" and sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_a_failing_row_is_reported_and_the_study_goes_on(monkeypatch, tmp_path):
    """measure_row replaced by a stand-in: one row's integration fails, the others are compared."""
    from argparse import Namespace

    from lagrangian_model.errors import IntegrationError

    def fake_row(args, scene, names, hops, grains, seed):
        if names[-1] == "particle_collisions":
            raise IntegrationError("grain 0, hop 17, at t = 0.003 s: the adaptive step fell below dt_min (do x)")
        scale = 2.0 if names[-1] == "fluid_acceleration" else 1.0
        row = {q: {"mean": scale * 4.0, "se": 0.4} for q in (*effects.QUANTITIES, "duration_s")}
        return {**row, "hops": 10, "hops_simulated": 10, "seconds_per_hop": scale * 1e-4, "hops_per_s": 1e4}

    monkeypatch.setattr(effects, "measure_row", fake_row)
    monkeypatch.setattr(effects, "SCENES", ("lee_hsu_run4",))
    monkeypatch.setattr(effects, "_default_names", lambda args, scene: ("drag", "lift", "added_mass", "gravity"))
    result = effects.effects_bench(Namespace(), 3, 2, None, quiet=True)
    rows = {r["row"]: r for r in result["scenes"][0]["rows"]}
    assert rows["+particle_collisions"]["failed"].startswith("grain 0")
    assert "relative_change" not in rows["+particle_collisions"]
    fa = rows["+fluid_acceleration"]
    assert fa["relative_change"]["length_D"]["value"] == pytest.approx(1.0)
    assert fa["relative_change"]["length_D"]["se"] == pytest.approx(2.0 * (0.05 ** 2 + 0.1 ** 2) ** 0.5)
    assert fa["cost_factor"] == pytest.approx(2.0)
    effects.write_csv(result, tmp_path / "t.csv")
    with open(tmp_path / "t.csv") as f:
        status = {x["row"]: x["available"] for x in csv.DictReader(f)}
    assert status["+particle_collisions"].startswith("failed: grain 0") and status["+fluid_acceleration"] == "yes"
    result["out"], result["files"] = str(tmp_path), []
    text = effects.render(result)
    assert "+particle_collisions failed: the adaptive step fell below dt_min\n" in text
    effects.plot(result, tmp_path / "t.png")
    assert (tmp_path / "t.png").stat().st_size > 0
