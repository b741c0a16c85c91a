"""The egress OCP the solver builds: where each phase starts and ends, the boundary conditions, the objective (the
time with its energy tie-break, or the energy) and IPOPT's options: the formulation's part of
:class:`~hepsopt.egress.solver.EgressSolver`."""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from ..ocp.multiphase import MultiphaseOCP
from ..physics import battery
from . import phases as egress_phases
from .result import TIME_ENERGY_TIE_S_PER_J


class FormulationMixin:
    """The OCP's part of the solver (``self`` is an :class:`~hepsopt.egress.solver.EgressSolver`)."""

    # --- the OCP ----------------------------------------------------------------------------------
    def _start_end(self, p: Any) -> tuple[Any, list[Any]]:
        """The start distance and each phase's end (m); a split phase's first part ends at ``split_s`` (numbers),
        free (None) in the OCP."""
        names = self.phase_names
        _, _, prob = egress_phases.split_parameters(p)
        start = -prob["start_distance_m"] if names[0] == "water" else 0.0 * prob["end_distance_m"]
        ends: list[Any] = []
        for k, name in enumerate(names):
            last = k == len(names) - 1
            if self.split is not None and self.split[0] <= k < self.split[0] + self.split[1]:
                ends.append(self.split_s[k - self.split[0]] if isinstance(p, np.ndarray) else None)
            elif name == "water":
                ends.append(0.0 * prob["end_distance_m"])
            elif name == "transition" and not last:
                ends.append(egress_phases.emergence_distance(p, self.options))
            else:
                ends.append(prob["end_distance_m"])
        return start, ends

    def _ocp(self) -> MultiphaseOCP:
        """The OCP of the problem's phases, scaled from the envelope law's trajectory."""
        n = len(self.phases)
        nx = len(self.states)
        x0 = ca.SX.sym("x0", nx * n)
        xf = ca.SX.sym("xf", nx * n)
        durations = ca.SX.sym("T", n)
        p = ca.SX.sym("p", len(egress_phases.PARAMETER_NAMES))
        _, _, prob = egress_phases.split_parameters(p)
        start, ends = self._start_end(p)
        veh, _, _ = egress_phases.split_parameters(p)
        e = [x0[0] - start, x0[1] - prob["start_speed_m_s"], x0[2]]
        names = ["s0", "v0", "E0"]
        if self.thermal_bound:
            e += [x0[3] - veh.initial_winding_temperature, x0[4] - veh.initial_housing_temperature]
            names += ["theta0", "theta_h0"]
            if "theta_p" in self.states:  # the propeller motor starts at the same temperatures
                e += [x0[5] - veh.initial_winding_temperature, x0[6] - veh.initial_housing_temperature]
                names += ["theta_p0", "theta_ph0"]
        i_soc = self.states.index(egress_phases.SOC) if egress_phases.SOC in self.states else -1
        if i_soc >= 0:
            e.append(x0[i_soc] - veh.soc_initial)
            names.append("soc0")
        lb, ub = [0.0] * len(e), [0.0] * len(e)
        for k in range(n):  # a split phase's parts end anywhere before its last part's end
            free = ends[k] is None
            e.append(xf[nx * k] - next(end for end in ends[k:] if end is not None) if free else xf[nx * k] - ends[k])
            lb.append(-np.inf if free else 0.0)
            ub.append(0.0)
        names += [f"s_end.{ph}" + (f".{k}" if self.split is not None else "")
                  for k, ph in enumerate(self.phase_names)]
        if self.problem.objective == "energy":
            e.append(ca.sum1(durations) - prob["max_time_s"])
            lb.append(-np.inf)
            ub.append(0.0)
            names.append("arrival_time")
            objective = xf[nx * (n - 1) + 2]
            if i_soc >= 0:  # the chemical energy the pack gives up, its R I^2 losses included
                objective = battery.chemical_energy_J(x0[i_soc], xf[nx * (n - 1) + i_soc], veh)
        else:
            objective = ca.sum1(durations)
            if self.options.drivetrain in ("single_motor", "two_motors"):
                # equal least times (a clutch that slips where the wheels are at their grip anyway; a propeller motor
                # turning a propeller out of the water): the least energy
                objective = objective + TIME_ENERGY_TIE_S_PER_J * xf[nx * (n - 1) + 2]
        phases = [egress_phases.with_scales(mp.ocp, t, sc)
                  for mp, (t, sc) in zip(self.phases, self._scales, strict=True)]
        return MultiphaseOCP(
            phases=phases, n_params=len(egress_phases.PARAMETER_NAMES),
            objective=ca.Function("objective", [x0, xf, durations, p], [objective]),
            boundary=ca.Function("boundary", [x0, xf, durations, p], [ca.vertcat(*e)]),
            boundary_lb=np.array(lb), boundary_ub=np.array(ub), boundary_names=tuple(names),
            objective_scale=self._objective_scale,
            control_regularization=float(self.problem.solver["regularization"]))

    @staticmethod
    def regularization_weights(problem: Any) -> tuple[float, float]:
        """(the problem's control regularisation, the homotopy's): the passes solve at the larger
        (``[solver] homotopy_regularization``), and the last step lowers it to the problem's own
        (``regularization``, default 1e-6) on the final mesh (:meth:`hepsopt.egress.EgressSolver.solve`); equal (or
        no regularisation at all): no homotopy."""
        r = float(problem.solver["regularization"])
        if r <= 0.0:
            return r, r
        return r, max(r, float(problem.solver["homotopy_regularization"]))

    def _ipopt(self) -> dict[str, Any]:
        solver = self.problem.solver
        opts: dict[str, Any] = {"max_iter": int(solver["max_iter"]), "tol": float(solver["tol"])}
        if self.time_limit_s is not None:
            opts["max_wall_time"] = float(self.time_limit_s)
        return opts
