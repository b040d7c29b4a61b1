"""Seam location in the hop driver: ``first_seam`` skips the crossings that cannot decide where
a step ends, and still lands exactly where locating every crossing would."""
import numpy as np
import pytest

from lagrangian_model.integrators import core
from lagrangian_model.integrators.accuracy import with_integrator
from lagrangian_model.model import SaltationModel
from lagrangian_model.scene import default_scene


@pytest.fixture(scope="module")
def model():
    return with_integrator(SaltationModel(default_scene()), "dopri5", 3.16e-3)


def steps_near_seams(model):
    """Trial steps (t, s, h) from the recorded states of the first hop, of several sizes, so that
    the switching functions (kinks near the bed, the drag law's Re_p = 1000) change sign over
    many of them, some several at once."""
    traj = model.hop(record=True, rtol=1e-6).trajectory
    for row in traj[::3]:
        for h in (2e-4, 1e-3, 4e-3, 1.5e-2):
            yield row[0], row[1:].copy(), h


def test_first_seam_lands_where_locating_every_crossing_does(model):
    m = model.compiled().module
    p, cfg = model.params, model.config()
    n_switch = m.N_SWITCH
    gap = min(cfg[core.RTOL], core.LANDING_GAP)
    work = np.zeros((core.work_rows(model.n_state), model.n_state))
    f = np.zeros(model.n_state)
    g0, g1, gp, est = (np.zeros(n_switch) for _ in range(4))
    tmp = np.zeros(model.n_state)
    landed = several = 0
    for t, s, h in steps_near_seams(model):
        m.dopri5_start(p, t, s, f, work)
        m.dopri5_step(p, t, s, f, h, work, cfg)
        m.switches(t, s, p, g0)
        m.switches(t + h, work[0].copy(), p, g1)
        changed = [i for i in range(n_switch) if g0[i] * g1[i] < 0.0]
        if not changed:
            continue
        several += len(changed) > 1
        every = min(m.locate(p, t, s, f, work, h, -1 - i, 0.0, tmp, gp, 0.0, g0[i], 1.0, g1[i])[0] for i in changed)
        th, _ = m.first_seam(p, t, s, f, work, h, g0, g1, gp, tmp, est, gap)
        if gap < every < 1.0 - gap:
            landed += 1
            assert th == every
        else:
            assert not gap < th < 1.0 - gap
    assert landed >= 5 and several >= 1
