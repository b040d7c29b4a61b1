"""``integrators.status_text``: the advice after a non-finite state depends on the integrator (it
once always ended "or an adaptive one", also when the method was adaptive); other statuses keep
their text."""
import numpy as np
import pytest

from lagrangian_model.errors import IntegrationError
from lagrangian_model.integrators import core, status_text
from lagrangian_model.model import SaltationModel


def _failure(method: str) -> str:
    res = np.zeros(core.N_RESULT_FIXED + 4)
    res[core.R_STATUS], res[core.R_T] = core.NON_FINITE, 0.01
    with pytest.raises(IntegrationError) as info:
        SaltationModel._raise_on_failure(res, method)
    return str(info.value)


@pytest.mark.parametrize("method", ["dopri5", "scipy_rk45", "scipy_lsoda"])
def test_an_adaptive_method_is_not_told_to_use_an_adaptive_method(method):
    text = _failure(method)
    assert "non-finite" in text and "adaptive one" not in text and "use an adaptive" not in text
    assert "'rosenbrock'" in text and "'exponential'" in text and "integrator.dt_min" in text


@pytest.mark.parametrize("method, other", [("rosenbrock", "'exponential'"), ("exponential", "'rosenbrock'")])
def test_a_stiff_safe_method_is_told_to_tighten_its_steps_or_try_the_other(method, other):
    text = _failure(method)
    assert "stiff-safe" in text and other in text and "integrator.rtol" in text and "integrator.dt_min" in text
    assert "use a stiff-safe" not in text


def test_a_fixed_step_method_is_told_a_smaller_dt_or_an_adaptive_method():
    text = _failure("rk4")
    assert "fixed-step 'rk4'" in text and "lower integrator.dt," in text and "adaptive" in text


def test_other_statuses_keep_their_text():
    assert status_text(core.STEP_TOO_SMALL, "dopri5") == core.STATUS_TEXT[core.STEP_TOO_SMALL]
