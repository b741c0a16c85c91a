"""Optimal energy management of the series hybrid over a whole mission, and its dynamic-programming check.

The vehicle follows the mission as the quasi-static simulator drives it (:mod:`hepsopt.hybrid`): the motor's
electrical power ``P_m`` of every step does not depend on where the electricity comes from, so it is computed
once (:func:`mission_demand`, with the battery's power limits at every SOC). What is left to choose is the
generator's electrical power ``P_g`` of every step; the battery gives the rest, ``P_b = P_m - P_g``. The
optimal EMS is the NLP (IPOPT through CasADi)

    min  sum_k fuel(P_g,k) dt_k
    s.t. SOC_k+1 = SOC_k - I(P_m,k - P_g,k, SOC_k) dt_k / Q        (the simulator's step, battery.step)
         SOC_0 = soc_initial,  SOC_N = the final SOC (default: the initial: charge-sustaining)
         soc_min <= SOC_k <= soc_max,  0 <= P_g,k <= P_rated,  -P_charge <= P_b,k <= P_discharge

with the engine's on/off relaxed: ``fuel`` is the fuel map's convex hull
(:func:`hepsopt.physics.generator.shared_fuel_rate_kg_s`), i.e. below its best point the engine runs there
for a share of the step. The optimum is so a **lower bound** of every on/off strategy on the same mission and
the same final SOC (the thermostat and the follower included, whatever their minimum on-time); its schedule
is replayed through the simulator (:class:`hepsopt.hybrid.Powertrain` with ``ems="schedule"``), which must
reproduce its SOC and its fuel (:attr:`OptimalEMS.replay_soc_error`).

The SOC is one state with the cycle's own 1 s steps as the mesh and the controls constant over a step: the
transcription is the simulator's step itself, so the replay is the verification of the NLP (the SOC moves by
about 1e-4 a step, so the step's error against the continuous ODE is below 1e-8 over a mission).

:func:`dynamic_programming` solves the same discrete problem by backward dynamic programming on an SOC grid
(the second method of the tests).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .. import interrupt
from ..errors import InfeasibleError, InputError, SolverError
from ..physics import battery, generator
from ..physics.options import ModelOptions
from ..vehicle import Vehicle

#: IPOPT settings of the optimal EMS (a smooth, nearly convex problem)
IPOPT = {"tol": 1e-9, "acceptable_tol": 1e-7, "max_iter": 500, "print_level": 0, "sb": "yes",
         "mu_strategy": "adaptive"}
#: with a free design: the adaptive barrier took 109 iterations on a 23 km range, monotone from 1e-3 took 43
IPOPT_DESIGN = {**IPOPT, "mu_strategy": "monotone", "mu_init": 1e-3}
#: the price of braking regeneration away, as a share of the fuel that energy costs at the best point: without it
#: a mission that burns no fuel leaves the brakes free, and the interior point brakes half of every regeneration
BRAKE_PRICE = 1e-3


@dataclass
class OptimalEMS:
    """The optimal generator schedule of a mission and what it took."""

    generator_W: np.ndarray  # noqa: N815  (per step, W)
    soc: np.ndarray  # SOC at the step boundaries (N + 1)
    fuel_kg: float
    soc_final: float
    status: str
    iterations: int
    build_s: float
    solve_s: float
    replay_soc_error: float = math.nan
    replay_fuel_rel_error: float = math.nan

    def summary(self) -> dict[str, Any]:
        """The numbers of ``mission.json``'s ``optimal`` entry."""
        return {"status": self.status, "fuel_lower_bound_kg": self.fuel_kg, "soc_final_required": self.soc_final,
                "iterations": self.iterations, "build_s": self.build_s, "solve_s": self.solve_s,
                "replay_soc_error": self.replay_soc_error, "replay_fuel_rel_error": self.replay_fuel_rel_error,
                "relaxation": "engine on/off relaxed to the fuel map's convex hull (time-shared best point); "
                              "no minimum on-time: a lower bound of every on/off strategy"}


def mission_demand(mission: Any, vehicle: Vehicle, options: ModelOptions) -> tuple[np.ndarray, np.ndarray]:
    """The step lengths (s) and the motor's electrical power (W, < 0 regenerating) of every step of a mission,
    as the simulator drives it with what any schedule could give: the battery's discharge limit plus the
    generator's rating, regeneration up to the battery's charge limit (``demand_only``: no SOC path is
    simulated, so the demand never depends on one; the optimal EMS keeps the SOC window and shares the
    limits between the battery and the generator itself)."""
    from .mission import drive_mission
    from .powertrain import Powertrain

    return demand_of(drive_mission(mission, Powertrain(vehicle, options, "schedule", demand_only=True)))


def demand_of(pt: Any) -> tuple[np.ndarray, np.ndarray]:
    """The step lengths (s) and the motor's electrical power (W) of a driven :class:`hepsopt.hybrid.Powertrain`."""
    s = pt.ledger.series
    return np.diff(np.append(np.asarray(s["t"]), pt.t)), np.asarray(s["P_motor"])


def _bounds(p_motor: np.ndarray, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray]:
    rated = vehicle.generator_power_kw * 1e3
    lo = np.maximum(p_motor - vehicle.battery_discharge_power_kw * 1e3, 0.0)
    hi = np.minimum(p_motor + vehicle.battery_charge_power_kw * 1e3, rated)
    if np.any(lo > hi + 1e-9):
        k = int(np.argmax(lo > hi + 1e-9))
        raise InfeasibleError(f"infeasible: pack power: at step {k} the motor's {p_motor[k] / 1e3:.2f} kW is beyond "
                              f"the battery's {vehicle.battery_discharge_power_kw:g} kW discharge limit plus the "
                              f"generator's {rated / 1e3:g} kW rating")
    return lo, np.maximum(hi, lo)


def infeasibility(dt: np.ndarray, p_motor: np.ndarray, vehicle: Vehicle, soc_final: float) -> str | None:
    """Why no generator schedule can follow a demand within the SOC window to ``soc_final``, in one line
    naming the binding limit (pack power, pack energy with the generator's rating, the final SOC, the
    tank), or None where these bounds do not show it. The highest SOC any schedule can hold at each step
    is the generator's highest power every step (the SOC capped at ``soc_max``: less generator there);
    the lowest, its lowest (floored at ``soc_min``: the generator makes up the rest)."""
    veh = vehicle
    lo, hi = _bounds(p_motor, veh)  # raises for pack power
    q, r = float(battery.charge_capacity_C(veh)), float(veh.battery_resistance_ohm)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    high = low = float(veh.soc_initial)
    for k in range(dt.size):
        for which, gen in (("high", hi[k]), ("low", lo[k])):
            s = high if which == "high" else low
            ocv = float(battery.open_circuit_voltage(s, veh))
            p_b = float(p_motor[k] - gen)
            if ocv * ocv - 4.0 * r * p_b < 0.0:
                s = -math.inf
            else:
                s = s - float(battery.current(p_b, ocv, r)) * dt[k] / q
            if which == "high":
                high = min(s, veh.soc_max)
            else:
                low = max(s, veh.soc_min)
        if high < veh.soc_min - 1e-9:
            return (f"infeasible: pack energy: even with the generator at its {veh.generator_power_kw:g} kW rating "
                    f"from the start the SOC falls below soc_min {veh.soc_min:g} at t = {t[k + 1]:.0f} s: the "
                    f"{veh.battery_capacity_kwh:g} kWh pack cannot buffer what the generator does not cover there")
        if low > veh.soc_max + 1e-9:
            return (f"infeasible: pack energy: even with the generator off the SOC rises above soc_max "
                    f"{veh.soc_max:g} at t = {t[k + 1]:.0f} s: the {veh.battery_capacity_kwh:g} kWh pack cannot "
                    f"store the regeneration")
    if high < soc_final - 1e-9:
        return (f"infeasible: final SOC {soc_final:g}: the generator at its {veh.generator_power_kw:g} kW rating "
                f"whenever the battery can take it reaches only SOC {high:.4f} by the end")
    if low > soc_final + 1e-9:
        return (f"infeasible: final SOC {soc_final:g}: with the generator off the regeneration leaves the SOC at "
                f"{low:.4f} at least")
    return None


def tank_shortfall(fuel_kg: float, vehicle: Vehicle) -> str | None:
    """A line naming the tank as the binding limit when ``fuel_kg`` is more than it holds, else None."""
    held = vehicle.fuel_tank_l * vehicle.fuel_density_kg_l
    if fuel_kg <= held * (1 + 1e-9):
        return None
    return (f"infeasible: tank: the least fuel the mission needs is {fuel_kg:.3f} kg "
            f"({fuel_kg / vehicle.fuel_density_kg_l:.2f} l); the tank holds {vehicle.fuel_tank_l:g} l")


def scaled_vehicle(vehicle: Vehicle, battery_capacity_kwh: Any, generator_power_kw: Any) -> dict[str, Any]:
    """The battery and generator quantities of a design (floats or CasADi symbols): the pack keeps its cells
    (the open-circuit voltage, the C-rates of its power limits and R x capacity), the generator its fuel map
    relative to its rating. Keys: Q_C, R_ohm, P_charge_W, P_discharge_W, P_rated_W, P_best_W."""
    e0 = vehicle.battery_capacity_kwh
    ratio = battery_capacity_kwh / e0
    rated = generator_power_kw * 1e3
    return {"Q_C": battery.charge_capacity_C(vehicle) * ratio, "R_ohm": vehicle.battery_resistance_ohm / ratio,
            "P_charge_W": vehicle.battery_charge_power_kw * 1e3 * ratio,
            "P_discharge_W": vehicle.battery_discharge_power_kw * 1e3 * ratio,
            "P_rated_W": rated, "P_best_W": vehicle.generator_best_power_fraction * rated}


@dataclass
class EnergyNLPResult:
    """A solve of :class:`EnergyNLP`: the design, the schedule and what it took."""

    battery_capacity_kwh: float
    generator_power_kw: float
    generator_W: np.ndarray  # noqa: N815
    brake_W: np.ndarray  # noqa: N815
    soc: np.ndarray
    fuel_kg: float
    objective: float
    status: str
    success: bool
    iterations: int
    solve_s: float


class EnergyNLP:
    """The fuel-optimal generator schedule over a demand as an NLP, optionally with the battery capacity (kWh)
    and the generator's rating (kW) as design variables (the sizing of the energy side).

    Variables: the design ``z = [E / E_ref, P_g / P_ref]``, then per step the SOC at its end, the generator's
    power (kW), its part above the best point (kW) and the regeneration braked away (kW). The motor's power is
    ``p0 + dm dpdm`` with ``dm`` the design's mass change (kg, linear in the design: ``mass_per_kwh``,
    ``mass_per_kw``) and ``dpdm`` its sensitivity (W/kg; None: 0). With ``free_design`` the generator's rating
    and the battery's power limits are rows of the design, ``mass_constant`` plus the linear part (the
    components' mass, kg) joins the fuel in the objective, and ``min_discharge_W`` bounds the pack's
    discharge limit from below (the egress's peak draw); else they are bounds and the design is the vehicle's.

    A free design is carried by a copy in every step, chained by ``z_k = z_k-1``: the steps then see only
    their neighbours, and the Hessian stays banded (one design column shared by every step made the
    derivatives' sparsity take minutes to build for 25,000 steps, against seconds)."""

    def __init__(self, dt: np.ndarray, p0: np.ndarray, vehicle: Vehicle, free_design: bool = False,
                 dpdm: np.ndarray | None = None, mass_per_kwh: float = 0.0, mass_per_kw: float = 0.0,
                 mass_constant: float = 0.0, min_discharge_W: float = 0.0,  # noqa: N803
                 ipopt: dict[str, Any] | None = None):
        t0 = time.perf_counter()
        self.veh, self.dt, self.p0, self.free = vehicle, np.asarray(dt, float), np.asarray(p0, float), free_design
        self.dpdm = np.zeros_like(self.p0) if dpdm is None else np.asarray(dpdm, float)
        n = self.n = int(self.dt.size)
        veh = vehicle
        self.e_ref, self.p_ref = float(veh.battery_capacity_kwh), float(veh.generator_power_kw)
        self.min_discharge_W = float(min_discharge_W)
        # one step as an SX function, mapped over the steps in an MX graph (built in a fraction of the time of
        # the flat SX graph; its Hessian keeps the steps' block structure)
        s1, s0, gk, ak, bk, pm0, sens, h = (ca.SX.sym(name) for name in
                                            ("soc1", "soc0", "g", "above", "brake", "p0", "dpdm", "dt"))
        z, z_prev = ca.SX.sym("z", 2), ca.SX.sym("z_prev", 2)
        e_kwh, p_kw = self.e_ref * z[0], self.p_ref * z[1]
        sc = scaled_vehicle(veh, e_kwh, p_kw)
        dm = mass_per_kwh * (e_kwh - self.e_ref) + mass_per_kw * (p_kw - self.p_ref)
        ocv = battery.open_circuit_voltage(s0, veh)
        p_b = pm0 + dm * sens - 1e3 * gk + 1e3 * bk
        current = battery.current(p_b, ocv, sc["R_ohm"])
        c = veh.generator_best_bsfc_g_kwh / 3.6e9  # kg per electrical J at the best point
        # the equality rows first (the SOC's defect in A*s, the design's chain), then the inequalities (<= 0)
        rows = [((s1 - s0) * sc["Q_C"] + current * h) / 100.0]
        if free_design:
            rows += [z[0] - z_prev[0], z[1] - z_prev[1]]
        self.n_equal = len(rows)
        rows.append(gk - ak - sc["P_best_W"] / 1e3)
        if free_design:
            rows += [gk - p_kw, (-p_b - sc["P_charge_W"]) / 1e3, (p_b - sc["P_discharge_W"]) / 1e3]
        step = ca.Function("energy_step", [s1, s0, gk, ak, bk, pm0, sens, h, z, z_prev],
                           [ca.vertcat(*rows),
                            generator.hull_fuel_rate_kg_s(1e3 * gk, veh, above=1e3 * ak, rated_W=1e3 * p_kw) * h,
                            BRAKE_PRICE * c * 1e3 * bk * h])
        self.n_rows = len(rows)
        design = ca.MX.sym("z", 2)
        soc, g, above, brake = (ca.MX.sym(name, n) for name in ("soc", "g", "above", "brake"))
        soc_prev = ca.vertcat(veh.soc_initial, soc[:-1])
        if free_design:
            copies = ca.MX.sym("z_steps", 2, n)
            z_steps, z_prevs = copies, ca.horzcat(design, copies[:, :-1])
            x_all = ca.vertcat(design, soc, g, above, brake, ca.vec(copies))
        else:  # a fixed design enters as constants (its bounds hold the same values)
            z_steps = z_prevs = ca.repmat(ca.DM([1.0, 1.0]), 1, n)
            x_all = ca.vertcat(design, soc, g, above, brake)
        step_rows, fuel, braked = step.map(n)(soc.T, soc_prev.T, g.T, above.T, brake.T, ca.DM(self.p0).T,
                                              ca.DM(self.dpdm).T, ca.DM(self.dt).T, z_steps, z_prevs)
        total_fuel = ca.sum2(fuel)
        objective = total_fuel + ca.sum2(braked)
        if free_design:
            objective = objective + (mass_constant + mass_per_kwh * self.e_ref * design[0]
                                     + mass_per_kw * self.p_ref * design[1])
        self._fuel = ca.Function("fuel", [x_all], [total_fuel])
        nlp = {"x": x_all, "f": objective, "g": ca.vec(step_rows.T)}  # by kind: every defect, then every split...
        opts = {"ipopt": {**(IPOPT_DESIGN if free_design else IPOPT), **(ipopt or {})}, "print_time": False,
                "error_on_fail": False}
        self.solver = ca.nlpsol("energy_nlp", "ipopt", nlp, opts)
        self.build_s = time.perf_counter() - t0

    def solve(self, soc_final: float | None = None,
              design_bounds: tuple[tuple[float, float], tuple[float, float]] | None = None,
              start: EnergyNLPResult | None = None) -> EnergyNLPResult:
        """Solve from the vehicle's ``soc_initial``. ``soc_final``: the SOC to end at (None: anywhere in the window
        with a free design, the initial SOC with a fixed one). With a free design, ``design_bounds`` ((kWh lo,
        hi), (kW lo, hi); equal bounds hold a design fixed; None: the vehicle's); a fixed-design NLP solves the
        vehicle's own battery and generator. ``start``: a result to start from."""
        veh, n = self.veh, self.n
        soc0 = float(veh.soc_initial)
        if soc_final is None and not self.free:
            soc_final = soc0
        if soc_final is not None and not veh.soc_min <= soc_final <= veh.soc_max:
            raise InputError(f"final SOC {soc_final:g}: allowed soc_min {veh.soc_min:g} to soc_max {veh.soc_max:g}")
        own = ((self.e_ref, self.e_ref), (self.p_ref, self.p_ref))
        (e_lo, e_hi), (p_lo, p_hi) = (design_bounds or own) if self.free else own
        c_dis = veh.battery_discharge_power_kw * 1e3 / self.e_ref  # W per kWh of the pack
        e_lo = max(e_lo, self.min_discharge_W / c_dis) if self.free else e_lo
        if e_lo > e_hi:
            raise InputError(f"battery_capacity_kwh: the egress's {self.min_discharge_W / 1e3:.2f} kW needs at least "
                             f"{self.min_discharge_W / c_dis:.2f} kWh at the pack's C-rate; allowed up to {e_hi:g}")
        z_lb = np.array([e_lo / self.e_ref, p_lo / self.p_ref])
        z_ub = np.array([e_hi / self.e_ref, p_hi / self.p_ref])
        regen = np.maximum(-self.p0, 0.0) / 1e3
        soc_lb, soc_ub = np.full(n, veh.soc_min), np.full(n, veh.soc_max)
        if soc_final is not None:
            soc_lb[-1] = soc_ub[-1] = soc_final
        if self.free:
            g_lb, g_ub, b_ub = np.zeros(n), np.full(n, p_hi), regen
        else:  # the vehicle's own battery and generator: their limits are bounds of the generator's power
            g_lb, g_ub = (b / 1e3 for b in _bounds(self.p0, veh))
            b_ub = np.zeros(n)
        lbx = [z_lb, soc_lb, g_lb, np.zeros(n), np.zeros(n)]
        ubx = [z_ub, soc_ub, g_ub, np.full(n, p_hi), b_ub]
        if self.free:
            lbx.append(np.tile(z_lb, n))
            ubx.append(np.tile(z_ub, n))
        lbx_a, ubx_a = np.concatenate(lbx), np.concatenate(ubx)
        if start is not None:
            z0 = np.array([start.battery_capacity_kwh / self.e_ref, start.generator_power_kw / self.p_ref])
            soc_g, g0, b0 = start.soc[1:], start.generator_W / 1e3, start.brake_W / 1e3
        else:  # the middle of the design range, the generator at the mean net demand, the SOC falling linearly
            z0 = 0.5 * (z_lb + z_ub)
            soc_end = soc_final if soc_final is not None else 0.5 * (soc0 + veh.soc_min)
            mean = (np.sum(self.p0 * self.dt) - (soc0 - soc_end) * self.e_ref * z0[0] * 3.6e6) / np.sum(self.dt)
            soc_g, g0, b0 = np.linspace(soc0, soc_end, n + 1)[1:], np.full(n, mean / 1e3), np.zeros(n)
        g0 = np.clip(g0, g_lb, g_ub)
        above0 = np.maximum(g0 - veh.generator_best_power_fraction * z0[1] * self.p_ref, 0.0)
        x0 = [z0, soc_g, g0, above0, b0] + ([np.tile(z0, n)] if self.free else [])
        x0_a = np.clip(np.concatenate(x0), lbx_a, ubx_a)
        m, q = self.n_rows, self.n_equal
        lbg = np.concatenate([np.zeros(q * n), np.full((m - q) * n, -np.inf)])
        ubg = np.zeros(m * n)
        t1 = time.perf_counter()
        with interrupt.guard(), interrupt.quiet_solver_warning():  # a Ctrl-C is an interrupt (exit 130)
            res = self.solver(x0=x0_a, lbx=lbx_a, ubx=ubx_a, lbg=lbg, ubg=ubg)
            interrupt.check()
        solve_s = time.perf_counter() - t1
        stats = self.solver.stats()
        xs = np.asarray(res["x"]).ravel()
        return EnergyNLPResult(
            battery_capacity_kwh=float(xs[0] * self.e_ref), generator_power_kw=float(xs[1] * self.p_ref),
            generator_W=1e3 * np.clip(xs[2 + n:2 + 2 * n], g_lb, g_ub),
            brake_W=1e3 * np.clip(xs[2 + 3 * n:2 + 4 * n], 0.0, b_ub),
            soc=np.concatenate([[soc0], xs[2:2 + n]]), fuel_kg=float(self._fuel(xs)), objective=float(res["f"]),
            status=str(stats.get("return_status", "?")), success=bool(stats.get("success", False)),
            iterations=int(stats.get("iter_count", -1)), solve_s=solve_s)


def solve_optimal_ems(dt: np.ndarray, p_motor: np.ndarray, vehicle: Vehicle, soc_final: float | None = None,
                      ipopt: dict[str, Any] | None = None) -> OptimalEMS:
    """The fuel-optimal generator schedule (W per step) for a demand (step lengths s, motor electrical power W),
    from the vehicle's ``soc_initial`` to ``soc_final`` (default: the initial SOC), with the vehicle's battery
    and generator."""
    veh = vehicle
    soc_end = float(veh.soc_initial) if soc_final is None else float(soc_final)
    if not veh.soc_min <= soc_end <= veh.soc_max:
        raise InputError(f"final SOC {soc_end:g}: allowed soc_min {veh.soc_min:g} to soc_max {veh.soc_max:g}")
    found = infeasibility(dt, p_motor, veh, soc_end)  # before the NLP: a one-line answer in a fraction of it
    if found:
        raise InfeasibleError(found)
    nlp = EnergyNLP(dt, p_motor, veh, ipopt=ipopt)
    res = nlp.solve(soc_end)
    if not res.success:
        if res.status in ("Infeasible_Problem_Detected", "Restoration_Failed"):
            raise InfeasibleError(f"infeasible: optimal EMS: IPOPT {res.status}: no schedule keeps the SOC in "
                                  f"[{veh.soc_min:g}, {veh.soc_max:g}] and ends at {soc_end:g} within the "
                                  "generator's and the battery's limits")
        raise SolverError(f"optimal EMS: IPOPT {res.status} after {res.iterations} iterations")
    short = tank_shortfall(res.fuel_kg, veh)
    if short:
        raise InfeasibleError(short)
    return OptimalEMS(generator_W=res.generator_W, soc=res.soc, fuel_kg=res.fuel_kg, soc_final=soc_end,
                      status=res.status, iterations=res.iterations, build_s=nlp.build_s, solve_s=res.solve_s)


def optimal_mission(mission: Any, vehicle: Vehicle, options: ModelOptions, soc_final: float | None = None
                    ) -> tuple[Any, OptimalEMS]:
    """Solve the optimal EMS of a mission and replay its schedule through the simulator: (the replayed
    :class:`hepsopt.hybrid.Powertrain`, with ``optimal`` set; the solution with its replay errors)."""
    from .mission import drive_mission
    from .powertrain import Powertrain

    dt, p_motor = mission_demand(mission, vehicle, options)
    sol = solve_optimal_ems(dt, p_motor, vehicle, soc_final)
    pt = drive_mission(mission, Powertrain(vehicle, options, "schedule", schedule=sol.generator_W, soc_window=False))
    soc = np.concatenate([[vehicle.soc_initial], pt.ledger.series["soc"]])
    sol.replay_soc_error = float(np.max(np.abs(soc - sol.soc)))
    sol.replay_fuel_rel_error = abs(pt.ledger.fuel_kg - sol.fuel_kg) / max(sol.fuel_kg, 1e-12)
    pt.optimal = sol
    pt.ems = "optimal"
    return pt, sol


def dynamic_programming(dt: np.ndarray, p_motor: np.ndarray, vehicle: Vehicle, soc_final: float | None = None,
                        n_soc: int = 201, n_power: int = 41) -> tuple[float, np.ndarray]:
    """The same problem as :func:`solve_optimal_ems` by backward dynamic programming, a reference for it.

    The SOC on a grid of ``n_soc`` points over the window (the cost-to-go interpolated linearly), the
    generator's power on ``n_power`` levels between the step's bounds plus the fuel map's best point (below
    it the hull's fuel is linear, so the optimum of a step is often there or at a bound). The window and the
    final SOC are held by steep linear penalties (kg per unit SOC outside), never by infinite costs: an
    infinity interpolated into its neighbours would make whole regions of the grid look infeasible, and a
    state where every option is infinite has no best option. The forward pass from the initial SOC chooses
    each step's power again against the stored cost-to-go (on levels twice as fine), rather than
    interpolating the grid's policy. Returns (the fuel kg of that forward pass, plus the penalty of any
    final-SOC miss; its generator schedule W)."""
    veh = vehicle
    soc0 = float(veh.soc_initial)
    soc_end = soc0 if soc_final is None else float(soc_final)
    grid = np.linspace(veh.soc_min, veh.soc_max, n_soc)
    lo, hi = _bounds(p_motor, veh)
    q = float(battery.charge_capacity_C(veh))
    r = float(veh.battery_resistance_ohm)
    c = veh.generator_best_bsfc_g_kwh / 3.6e9
    penalty = 50.0 * c * veh.battery_capacity_kwh * 3.6e6  # kg per unit SOC: far above the fuel of a charge
    best = float(generator.best_power_W(veh))
    n = dt.size

    def step(k: int, s: np.ndarray, gen: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p_b = p_motor[k] - gen
        ocv = battery.open_circuit_voltage(s, veh)
        # beyond the pack's largest power the current is taken at that power (and the step is penalised)
        i = battery.current(np.minimum(p_b, ocv * ocv / (4.0 * r)), ocv, r)
        fuel = generator.hull_fuel_rate_kg_s(gen, veh) * dt[k]
        return s - i * dt[k] / q, fuel + penalty * np.maximum(p_b - ocv * ocv / (4.0 * r), 0.0)

    def cost(k: int, s: np.ndarray, gen: np.ndarray, to_go: np.ndarray) -> np.ndarray:
        s_next, fuel = step(k, s, gen)
        outside = np.maximum(veh.soc_min - s_next, 0.0) + np.maximum(s_next - veh.soc_max, 0.0)
        return fuel + np.interp(s_next, grid, to_go) + 10.0 * penalty * outside

    def levels(k: int, count: int) -> np.ndarray:
        return np.unique(np.concatenate([lo[k] + (hi[k] - lo[k]) * np.linspace(0.0, 1.0, count),
                                         [min(max(best, lo[k]), hi[k])]]))

    to_go = np.empty((n + 1, n_soc))
    to_go[n] = penalty * np.abs(grid - soc_end)
    for k in range(n - 1, -1, -1):
        total = cost(k, grid[:, None], levels(k, n_power)[None, :], to_go[k + 1])
        to_go[k] = total.min(axis=1)
    s, fuel_total, sched = soc0, 0.0, np.empty(n)
    for k in range(n):
        gen = levels(k, 2 * n_power - 1)
        j = int(np.argmin(cost(k, np.full(gen.size, s), gen, to_go[k + 1])))
        s_arr, f = step(k, np.array([s]), gen[j:j + 1])
        s, fuel_total, sched[k] = float(s_arr[0]), fuel_total + float(f[0]), float(gen[j])
    return fuel_total + penalty * abs(s - soc_end), sched
