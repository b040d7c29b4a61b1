"""A new integrator is its module, one line in INTEGRATORS and the generated defaults
(docs/architecture.md): a throwaway method added that way (Heun's explicit trapezoid rule, order
2) is selectable in a case, compiled into the scene's program, runs a hop through the public
API with its declared order, and changes the generated defaults in the method's line only."""
import textwrap

import numpy as np
import pytest

from lagrangian_model.integrators import INTEGRATORS, Integrator
from lagrangian_model.model import SaltationModel
from lagrangian_model.scene import DEFAULTS_FILE, default_scene
from scripts import defaults_file

HEUN = '''\
"""Heun's explicit trapezoid rule, fixed step, order 2, cubic Hermite dense output."""
from lagrangian_model.integrators.core import M0, derivative, hermite
from lagrangian_model.program_parts import N_STATE, per_program


@per_program
def heun_start(p, t, s, f, work):
    derivative(p, t, s, f, work[2])


@per_program
def heun_step(p, t, s, f, h, work, cfg):
    y, k2, lam = work[M0], work[M0 + 1], work[M0 + 2]
    for i in range(N_STATE):
        y[i] = s[i] + h * f[i]
    derivative(p, t + h, y, k2, lam)
    for i in range(N_STATE):
        work[0][i] = s[i] + 0.5 * h * (f[i] + k2[i])
    derivative(p, t + h, work[0], work[1], work[3])
    return 0.0, 2


@per_program
def heun_dense(s, f, work, h, theta, out):
    hermite(s, f, work[0], work[1], h, theta, out)
'''


@pytest.fixture
def heun(tmp_path, monkeypatch):
    """The recipe: the method's module (file 1) and its line in INTEGRATORS (file 2)."""
    (tmp_path / "throwaway_heun.py").write_text(HEUN)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(INTEGRATORS, "heun", Integrator("heun", 2, False, 1, False, "throwaway_heun"))
    return "heun"


def test_a_registered_integrator_is_compiled_and_runs_a_hop_with_its_order(heun):
    # a smooth right-hand side (the grain's lowest point stays above the log law's origin), as in
    # tests/convergence/test_orders.py, so that the order is not masked by the kink of U(y)
    scene = default_scene().replace({"integrator": {"method": heun},
                                     "bed": {"contact_height_D": 0.7}, "initial": {"height_D": 0.8}})
    model = SaltationModel(scene)
    assert model.method == heun
    assert "def heun_step(" in model.compiled().source and "\nstep = heun_step\n" in model.compiled().source
    ref = model.hop(method="dopri5", rtol=1e-12)
    dts = ref.duration_s / np.array([100.0, 200.0, 400.0])
    errors = [abs(model.hop(dt=dt).length_m - ref.length_m) / ref.length_m for dt in dts]
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert slope == pytest.approx(INTEGRATORS[heun].order, abs=0.5), errors
    assert errors[-1] < 1e-4


def test_the_generated_defaults_change_in_the_method_line_only(heun):
    """File 3: ``python -m scripts.defaults_file`` lists the new method; nothing else changes."""
    old, new = DEFAULTS_FILE.read_text().splitlines(), defaults_file.render().splitlines()
    changed = [(a, b) for a, b in zip(old, new) if a != b]
    assert len(old) == len(new) and len(changed) == 1
    assert changed[0][0].startswith("method = ") and "| heun |" in changed[0][1]
