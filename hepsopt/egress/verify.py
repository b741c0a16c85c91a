"""The verification of an egress solution: its outputs, the limits between the collocation points and the
replay of its controls (:class:`VerifyMixin`, a part of :class:`hepsopt.egress.solver.EgressSolver`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..ocp.refine import (
    LIMIT_CHECK_POINTS,
    path_excess,
)
from ..ocp.replay import IntervalIntegrator, hermite_crossing, replay_phase
from ..ocp.solution import Solution
from ..physics.powertrain import propeller_motor
from . import phases as egress_phases


class VerifyMixin:
    """The verification's part of :class:`~hepsopt.egress.solver.EgressSolver`."""

    def phase_outputs(self, k: int, sol: Solution, p: np.ndarray, states: tuple[str, ...] | None = None
                      ) -> dict[str, np.ndarray]:
        """Every named output of phase ``k`` at its state nodes (controls extrapolated to the first node).
        ``states``: the solution's states, when they are not this solver's (a guess without the winding
        temperature)."""
        ph = sol.phases[k]
        states = states or self.states
        mp = self.phases[k] if states == self.states else egress_phases.egress_phase(
            self.phases[k].name, self.options, self.eps, "theta" in states)
        t = ph.t_nodes
        u = ph.controls_at(t)
        out = np.asarray(mp.outputs(ph.x, u, p))
        series = {n: out[i] for i, n in enumerate(mp.output_names)}
        series.update({"t": ph.t_start + t, **{n: ph.x[i] for i, n in enumerate(states)}})
        return series

    def limits_between_points(self, sol: Solution, p: np.ndarray, points: int = LIMIT_CHECK_POINTS,
                              outputs: list[dict[str, np.ndarray]] | None = None) -> list[dict[str, Any]]:
        """Every path limit of every phase checked along the solution's own polynomials, where the NLP
        does not look: at ``points`` equally spaced times of each interval, its start (the control
        polynomial extrapolated) and its end included (:func:`hepsopt.ocp.refine.path_excess`). One
        entry per phase and limit: ``excess`` (the quantity minus its limit at the worst point, in
        ``unit``; negative, the least margin), ``relative`` (that over the limit's largest size in the
        phase: T_max, P_max, the top speed, mu*N_rear at the nodes, the weight for the front axle's
        load) and where (``t_s``, ``s_m``). ``outputs``: the solution's :meth:`phase_outputs`, when the
        caller has them."""
        entries: list[dict[str, Any]] = []
        for k, ph in enumerate(sol.phases):
            mp = self.phases[k]
            if mp.ocp.path is None or not mp.ocp.path_names:
                continue
            excess, t, x = path_excess(mp.ocp, ph, p, points)
            out = outputs[k] if outputs is not None else self.phase_outputs(k, sol, p)  # the limits' sizes
            veh = egress_phases.phase_vehicle(mp.name, p)
            size = {"torque": float(np.max(out["T_max"])), "power": float(np.max(out["P_max"])),
                    "prop_speed": veh.max_speed_rad_s, "wheel_speed": veh.max_speed_rad_s,
                    "traction": max(float(np.max(out.get("F_traction_max", 0.0))), 1.0),
                    "front_load": veh.weight_N, "battery_discharge": 1e3 * veh.battery_discharge_power_kw,
                    "battery_charge": 1e3 * veh.battery_charge_power_kw, "soc_low": 1.0, "soc_high": 1.0,
                    "bus_power": 1e3 * veh.battery_discharge_power_kw}
            if "T_max_prop_motor" in out:  # the propeller motor's (drivetrain = two_motors)
                pm = propeller_motor(veh)
                size.update({"prop_torque": pm.max_torque_nm, "prop_power": pm.peak_power_W,
                             "prop_speed": pm.max_speed_rad_s})
            for r, name in enumerate(mp.ocp.path_names):
                unit, factor = egress_phases.PATH_UNITS[name]
                value = excess[r].ravel() * factor
                i = int(np.argmax(value))
                entries.append({"phase": ph.name, "limit": name, "unit": unit, "excess": float(value[i]),
                                "relative": float(value[i]) / size[name], "t_s": ph.t_start + float(t.ravel()[i]),
                                "s_m": float(x[0].ravel()[i])})
        return entries

    def verify(self, sol: Solution, p: np.ndarray, outputs: list[dict[str, np.ndarray]] | None = None
               ) -> dict[str, Any]:
        """Replay the optimal controls through an adaptive integrator (CVODES, rtol 1e-10, see
        :mod:`hepsopt.ocp.replay`), phase after phase from the replayed end of the previous one, and
        compare the states at every node and the arrival time at the end distance; check the path limits
        between the points (:meth:`limits_between_points`, given the solution's ``outputs`` if there)."""
        scale = np.max([np.abs(ph.x).max(axis=1) for ph in sol.phases], axis=0)
        floor = np.full(scale.size, 0.1)  # 0.1 for the speed, the temperatures and the SOC
        floor[[0, 2]] = 1.0  # 1 m, 1 J
        scale = np.maximum(scale, floor)
        x0 = sol.phases[0].x[:, 0].copy()
        worst = 0.0
        per_phase = []
        _, ends = self._start_end(p)
        t_arrive = float("nan")
        for k, ph in enumerate(sol.phases):
            key = (k, ph.degree)
            if key not in self._replayers:
                self._replayers[key] = IntervalIntegrator(self.phases[k].ocp, ph.degree,
                                                          len(egress_phases.PARAMETER_NAMES))
            sim_x = replay_phase(self._replayers[key], ph, p, x0)
            err = float(np.max(np.abs(sim_x - ph.x) / scale[:, None]))
            per_phase.append({"phase": ph.name, "max_rel_error": err, "end_state_sim": sim_x[:, -1].tolist()})
            worst = max(worst, err)
            if k == len(sol.phases) - 1:
                t_arrive = ph.t_start + hermite_crossing(ph.t_nodes, sim_x[0], sim_x[1], float(ends[k]))
            x0 = sim_x[:, -1]
        t_err = abs(t_arrive - sol.final_time) / sol.final_time if math.isfinite(t_arrive) else float("inf")
        between = self.limits_between_points(sol, p, outputs=outputs)
        return {"max_rel_error": max(worst, t_err), "state_rel_error": worst, "final_time_rel_error": t_err,
                "replayed_final_time_s": t_arrive, "phases": per_phase, "limits_between_points": between,
                "limits_between_points_per_interval": LIMIT_CHECK_POINTS,
                "worst_limit_excess_rel": max((e["relative"] for e in between), default=0.0)}

