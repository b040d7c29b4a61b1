"""``scipy.integrate.solve_ivp`` with the same physics: the trusted reference backend.

The right-hand side is the model's compiled derivative called from Python; the bed contact
is a terminal event, the peak height comes from the dense output.
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from ..errors import IntegrationError
from ..hop import Hop


def scipy_hop(model, state, method: str = "RK45", rtol: float | None = None, record: bool = False) -> Hop:
    """One hop with ``solve_ivp`` (``method`` RK45, LSODA, Radau, ...); same output as the compiled path."""
    integ = model.scene.integrator
    rtol = integ["rtol"] if rtol is None else rtol
    d, ustar = model.diameter, model.scene.flow["ustar"]
    atol = integ["atol"] * np.array([d, d, ustar, ustar])
    counter = [0]

    def rhs(t, s):
        counter[0] += 1
        return model.acceleration(s)

    y_c = model.y_contact

    def contact(t, s):
        return s[1] - y_c
    contact.terminal = True
    contact.direction = -1

    events = [contact]
    starts_low = state[1] <= y_c
    if starts_low:
        # launched from the contact height or below: falling back before clearing it ends
        # the hop at its peak (a failed launch), as in the compiled driver
        def peak_below(t, s):
            return s[3] if s[1] <= y_c else 1.0
        peak_below.terminal = True
        peak_below.direction = -1
        events.append(peak_below)

    sol = solve_ivp(rhs, (0.0, integ["t_max"]), state, method=method, rtol=rtol, atol=atol,
                    events=events, dense_output=True)
    hit = [i for i, te in enumerate(sol.t_events) if len(te)]
    if sol.status != 1 or not hit:
        raise IntegrationError(f"solve_ivp {method}: no bed contact ({sol.message})")
    which = min(hit, key=lambda i: sol.t_events[i][0])
    t_end = float(sol.t_events[which][0])
    impact = np.array(sol.y_events[which][0])
    cleared = which == 0
    if cleared:
        impact[1] = y_c
    else:
        impact[3] = 0.0
    # peak: where v changes sign on the dense output
    ts = sol.t
    v = sol.y[3]
    peak = float(np.max(sol.y[1]))
    for i in np.nonzero((v[:-1] > 0) & (v[1:] <= 0))[0]:
        tp = brentq(lambda t: sol.sol(t)[3], ts[i], min(ts[i + 1], t_end), xtol=1e-15)
        peak = max(peak, float(sol.sol(tp)[1]))
    traj = np.column_stack([ts, sol.y.T]) if record else None
    return Hop(launch=np.array(state, float), impact=impact, duration_s=t_end, peak_y_m=peak,
               diameter_m=d, n_rhs=counter[0], n_accepted=len(ts) - 1, n_rejected=None, trajectory=traj,
               cleared_bed=cleared)
