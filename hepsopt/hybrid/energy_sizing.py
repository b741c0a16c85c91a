"""Sizing the energy side: the battery capacity and the generator rating for a required range.

The paper's future work asks for "the generator power and battery size that reach a required range as
efficiently as possible" by a swarm optimiser. hepsopt answers it twice, on the same model:

* **gradient-based co-design** (:func:`size_gradient`): one NLP (:class:`hepsopt.ems.EnergyNLP` with a free
  design) in which the battery capacity, the generator's rating and the optimal generator schedule over the
  whole range mission are the variables, minimising the components' mass plus the fuel burnt;
* **a swarm** (:func:`size_swarm`): ``scipy.optimize.differential_evolution`` over the two design variables,
  each evaluation a forward simulation of the mission under the paper's thermostat (:func:`thermostat_run`),
  as the paper proposes.

Both see the same mission demand (:class:`RangeDemand`): the motor's electrical power of every step at the
packaged design and its sensitivity to the vehicle's mass (the road loads are linear in the mass; the
water resistance and the motor's loss map nearly so), regeneration up to the motor's envelope with the
battery's charge limit applied in the energy model. Both meet the same constraints: the SOC stays in its
window, the battery's power limits hold, the pack delivers the egress's peak draw alone (the generator may
be off at the slipway) and the fuel stays within the tank. Each design is then checked by the full
simulator at its own mass (:func:`verify_design`) and by the egress at that mass.

The design scales the packaged components: the pack keeps its cells (OCV, C-rates, R x capacity), the
generator its fuel map relative to its rating (:func:`hepsopt.ems.scaled_vehicle`); their masses follow
:data:`MASS_MODEL` and change the vehicle's mass.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import InputError
from ..physics import battery, generator
from ..physics.options import ModelOptions
from ..vehicle import FIELDS, Vehicle
from .range_spec import DESIGN, MASS_MODEL, SWARM, RangeSpec, load_range_sizing, range_mission

__all__ = ["DESIGN", "MASS_MODEL", "SWARM", "DesignAnswer", "RangeDemand", "RangeSpec", "design_nlp", "design_vehicle",
           "load_range_sizing", "optimal_fuel_at", "range_demand", "range_mission", "size_gradient", "size_range",
           "size_swarm", "thermostat_run", "verify_design"]


# --- the mission's demand ----------------------------------------------------------------------------------
@dataclass
class RangeDemand:
    """The range mission's motor demand at the packaged design and its mass sensitivity, and the egress's."""

    dt: np.ndarray
    p0: np.ndarray  # motor electrical power per step (W), regeneration up to the motor envelope
    dpdm: np.ndarray  # its change per kg of vehicle mass (W/kg)
    mass_kg: float
    distance_km: float
    trace_miss_s: float
    egress_peak_W: float = 0.0  # noqa: N815
    egress_time_s: float = math.nan
    build_s: float = 0.0


#: the mass step (kg) of the demand's sensitivity (a central difference)
MASS_STEP_KG = 25.0


def design_vehicle(spec: RangeSpec, vehicle: Vehicle, battery_capacity_kwh: float, generator_power_kw: float
                   ) -> Vehicle:
    """The vehicle with a design's battery and generator: the pack's cells and the generator's map scaled, and
    the mass changed by the components' mass change (gross and curb)."""
    from .ems import scaled_vehicle

    sc = scaled_vehicle(vehicle, battery_capacity_kwh, generator_power_kw)
    dm = spec.component_mass_kg(battery_capacity_kwh, generator_power_kw) - spec.component_mass_kg(
        vehicle.battery_capacity_kwh, vehicle.generator_power_kw)
    return vehicle.replace(mass_kg=vehicle.mass_kg + dm, curb_mass_kg=vehicle.curb_mass_kg + dm,
                           battery_capacity_kwh=battery_capacity_kwh, battery_resistance_ohm=sc["R_ohm"],
                           battery_charge_power_kw=sc["P_charge_W"] / 1e3,
                           battery_discharge_power_kw=sc["P_discharge_W"] / 1e3, generator_power_kw=generator_power_kw)


def range_demand(spec: RangeSpec, vehicle: Vehicle, options: ModelOptions, centre_kg: float = 0.0) -> RangeDemand:
    """The demand of the range mission (three simulator passes: ``centre_kg`` from the packaged mass and
    +/- MASS_STEP_KG around it), expressed about the packaged mass, and the peak electrical power of the egress
    (its full-envelope run) at the packaged mass."""
    from .ems import demand_of
    from .mission import drive_mission
    from .powertrain import Powertrain

    t0 = time.perf_counter()
    mission = range_mission(spec)
    free = {"battery_charge_power_kw": FIELDS["battery_charge_power_kw"].high}  # regeneration up to the motor
    driven = [drive_mission(mission, Powertrain(vehicle.replace(mass_kg=vehicle.mass_kg + dm,
                                                               curb_mass_kg=vehicle.curb_mass_kg + dm, **free),
                                                options, "schedule", demand_only=True))
              for dm in (centre_kg, centre_kg + MASS_STEP_KG, centre_kg - MASS_STEP_KG)]
    runs = [demand_of(pt) for pt in driven]
    last = driven[0]
    dt, p_c = runs[0]
    if any(r[0].size != dt.size for r in runs):
        raise InputError("the range mission's steps changed with the mass: the demand is not differentiable here")
    dpdm = (runs[1][1] - runs[2][1]) / (2 * MASS_STEP_KG)
    out = RangeDemand(dt=dt, p0=p_c - centre_kg * dpdm, dpdm=dpdm, mass_kg=vehicle.mass_kg,
                      distance_km=last.ledger.distance_m / 1e3, trace_miss_s=last.ledger.time_short_s)
    if spec.egress:
        eg = Powertrain(vehicle, options, "schedule", demand_only=True)
        out.egress_time_s = eg.egress(spec.egress)
        out.egress_peak_W = float(np.max(eg.ledger.series["P_motor"]))
    out.build_s = time.perf_counter() - t0
    return out


def _motor_power(demand: RangeDemand, spec: RangeSpec, vehicle: Vehicle, e_kwh: float, p_kw: float) -> np.ndarray:
    dm = spec.component_mass_kg(e_kwh, p_kw) - spec.component_mass_kg(vehicle.battery_capacity_kwh,
                                                                       vehicle.generator_power_kw)
    return demand.p0 + dm * demand.dpdm


# --- the swarm's forward model: the thermostat over the demand ----------------------------------------------
def thermostat_run(demand: RangeDemand, spec: RangeSpec, vehicle: Vehicle, battery_capacity_kwh: float,
                   generator_power_kw: float) -> dict[str, Any]:
    """The paper's thermostat EMS over the range demand at a design: the same rules as
    :class:`hepsopt.hybrid.Powertrain` (on at the low threshold, off at the high one after its least on-time,
    the best-BSFC point; while regenerating beyond the charge limit the generator gives less, never below its
    least load, and the brakes take the rest). Returns the fuel (kg), the SOC's lowest and final values and the
    constraint violation (0: feasible: SOC in the window, the battery's limits, the egress's draw, the tank)."""
    from .ems import scaled_vehicle

    veh = design_vehicle(spec, vehicle, battery_capacity_kwh, generator_power_kw)
    sc = scaled_vehicle(vehicle, battery_capacity_kwh, generator_power_kw)
    p_m = _motor_power(demand, spec, vehicle, battery_capacity_kwh, generator_power_kw)
    q, r = float(sc["Q_C"]), float(sc["R_ohm"])
    v_empty, v_span = veh.battery_ocv_empty_v, veh.battery_ocv_full_v - veh.battery_ocv_empty_v
    p_ch, p_dis, best = float(sc["P_charge_W"]), float(sc["P_discharge_W"]), float(sc["P_best_W"])
    least = generator.LOAD_RANGE[0] * sc["P_rated_W"]
    low, high, min_on = veh.thermostat_soc_low, veh.thermostat_soc_high, veh.generator_min_on_s
    soc = float(veh.soc_initial)
    soc_lo, soc_hi = soc, soc
    on, on_since, t, fuel, over = False, 0.0, 0.0, 0.0, 0.0
    for k in range(p_m.size):
        dt, pm = float(demand.dt[k]), float(p_m[k])
        if not on and soc <= low:
            on, on_since = True, t
        elif on and soc >= high and t - on_since >= min_on:
            on = False
        charge = 0.0 if soc >= veh.soc_max else p_ch
        gen = best if on else 0.0
        if pm < 0.0:  # regeneration into what the charge limit leaves beside the running generator; brakes the rest
            pm = max(pm, -max(charge - gen, 0.0))
        if gen > 0.0 and pm - gen < -charge:
            gen = max(pm + charge, least)
        p_b = pm - gen
        over = max(over, p_b - p_dis)
        ocv = v_empty + v_span * soc
        disc = ocv * ocv - 4.0 * r * p_b
        if disc <= 0.0:
            return {"fuel_kg": fuel, "soc_min": soc_lo, "soc_final": soc, "violation": math.inf,
                    "violated": ["battery_power"]}
        soc -= battery.current(p_b, ocv, r) * dt / q
        soc_lo, soc_hi = min(soc_lo, soc), max(soc_hi, soc)
        if gen > 0.0:
            fuel += generator.fuel_rate_kg_s(gen, veh) * dt
        t += dt
    tank = veh.fuel_tank_l * veh.fuel_density_kg_l
    parts = {"soc_window": max(veh.soc_min - soc_lo, 0.0) + max(soc_hi - veh.soc_max, 0.0),
             "discharge_limit": max(over - 1e-6, 0.0) / 1e4,
             "egress_peak": max(demand.egress_peak_W * (1 - 1e-7) - p_dis, 0.0) / 1e4,
             "tank": max(fuel - tank, 0.0) / tank}
    return {"fuel_kg": fuel, "soc_min": soc_lo, "soc_final": soc, "violation": sum(parts.values()),
            "violated": [k for k, v in parts.items() if v > 0.0]}


@dataclass
class DesignAnswer:
    """One method's design and what it cost to find."""

    method: str
    battery_capacity_kwh: float
    generator_power_kw: float
    component_mass_kg: float
    fuel_kg: float
    objective_kg: float
    evaluations: int
    seconds: float
    status: str
    details: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready numbers."""
        return {k: getattr(self, k) for k in ("method", "battery_capacity_kwh", "generator_power_kw",
                                               "component_mass_kg", "fuel_kg", "objective_kg", "evaluations",
                                               "seconds", "status")} | {"details": self.details}


#: the penalty (kg per unit of violation) of the swarm's infeasible designs
PENALTY_KG = 1e4


def size_swarm(spec: RangeSpec, demand: RangeDemand, vehicle: Vehicle) -> tuple[DesignAnswer, np.ndarray]:
    """The paper's way: differential evolution over (battery kWh, generator kW), each evaluation a forward
    thermostat run; infeasible designs pay :data:`PENALTY_KG` per unit of violation. Returns the answer and every
    evaluation as rows (kWh, kW, objective kg, violation)."""
    from scipy.optimize import differential_evolution

    evals: list[tuple[float, float, float, float]] = []

    def objective(x: np.ndarray) -> float:
        run = thermostat_run(demand, spec, vehicle, float(x[0]), float(x[1]))
        obj = spec.component_mass_kg(float(x[0]), float(x[1])) + run["fuel_kg"]
        evals.append((float(x[0]), float(x[1]), obj, run["violation"]))
        return obj + PENALTY_KG * run["violation"] if math.isfinite(run["violation"]) else 1e9

    t0 = time.perf_counter()
    sw = spec.swarm
    res = differential_evolution(objective, [spec.bounds[n] for n in DESIGN], popsize=sw["popsize"],
                                 maxiter=sw["maxiter"], seed=sw["seed"], tol=1e-8, polish=False, updating="deferred")
    seconds = time.perf_counter() - t0
    e, p = float(res.x[0]), float(res.x[1])
    run = thermostat_run(demand, spec, vehicle, e, p)
    feasible = run["violation"] == 0.0
    ans = DesignAnswer("swarm (differential evolution, thermostat EMS)", e, p, spec.component_mass_kg(e, p),
                       run["fuel_kg"], spec.component_mass_kg(e, p) + run["fuel_kg"], int(res.nfev), seconds,
                       "feasible" if feasible else "infeasible",
                       {"generations": int(res.nit), "soc_min": run["soc_min"], "soc_final": run["soc_final"],
                        "message": str(res.message)})
    return ans, np.array(evals)


def design_nlp(spec: RangeSpec, demand: RangeDemand, vehicle: Vehicle, min_discharge_W: float) -> Any:  # noqa: N803
    """The co-design NLP of a range demand (:class:`hepsopt.ems.EnergyNLP` with a free design and the mass
    model); ``min_discharge_W``: the least discharge limit of the pack (the egress's peak draw)."""
    from .ems import EnergyNLP

    m = spec.mass
    return EnergyNLP(demand.dt, demand.p0, vehicle, free_design=True, dpdm=demand.dpdm,
                     mass_per_kwh=1.0 / m["battery_specific_energy_kwh_kg"],
                     mass_per_kw=m["generator_specific_mass_kg_kw"], mass_constant=m["generator_base_kg"],
                     min_discharge_W=min_discharge_W)


def size_gradient(spec: RangeSpec, demand: RangeDemand, vehicle: Vehicle, start: Any = None
                  ) -> tuple[DesignAnswer, Any]:
    """Gradient-based co-design: the design and the optimal generator schedule in one NLP (IPOPT, exact
    derivatives), charge-depleting (the final SOC free in the window); ``start``: a result to start from.
    Returns the answer and the NLP's result."""
    t0 = time.perf_counter()
    nlp = design_nlp(spec, demand, vehicle, demand.egress_peak_W)
    res = nlp.solve(None, design_bounds=(spec.bounds[DESIGN[0]], spec.bounds[DESIGN[1]]), start=start)
    seconds = time.perf_counter() - t0
    stats = nlp.solver.stats()
    e, p = res.battery_capacity_kwh, res.generator_power_kw
    tank = vehicle.fuel_tank_l * vehicle.fuel_density_kg_l
    status = "optimal" if res.success and res.fuel_kg <= tank else ("over the tank" if res.success else res.status)
    ans = DesignAnswer("gradient (IPOPT co-design, optimal EMS)", e, p, spec.component_mass_kg(e, p), res.fuel_kg,
                       spec.component_mass_kg(e, p) + res.fuel_kg,
                       int(stats.get("n_call_nlp_f", 0)) + int(stats.get("n_call_nlp_grad_f", 0)), seconds, status,
                       {"iterations": res.iterations, "build_s": nlp.build_s, "solve_s": res.solve_s,
                        "ipopt_status": res.status, "soc_min": float(res.soc.min()), "soc_final": float(res.soc[-1]),
                        "hessian_evaluations": int(stats.get("n_call_nlp_hess_l", 0))})
    return ans, res


def optimal_fuel_at(spec: RangeSpec, demand: RangeDemand, vehicle: Vehicle, battery_capacity_kwh: float,
                    generator_power_kw: float) -> float | None:
    """The optimal EMS's fuel (kg, charge-depleting) at a fixed design: the free-design NLP with its design's
    bounds closed; None where no schedule is feasible."""
    nlp = design_nlp(spec, demand, vehicle, 0.0)
    res = nlp.solve(None, design_bounds=((battery_capacity_kwh, battery_capacity_kwh),
                                         (generator_power_kw, generator_power_kw)))
    return res.fuel_kg if res.success else None


#: re-linearisations of the demand about the design's mass at most, and the replay's final-SOC gap that ends them
RELINEARISE_ROUNDS = 3
REPLAY_SOC_TOL = 1e-4


def verify_design(spec: RangeSpec, vehicle: Vehicle, options: ModelOptions, battery_capacity_kwh: float,
                  generator_power_kw: float, schedule: np.ndarray | None = None, egress: bool = True,
                  thermostat: bool = True) -> dict[str, Any]:
    """Re-simulate the range mission with the full simulator at a design's own mass: under the thermostat,
    and (with ``schedule``, W per step) the optimal schedule replayed; and the egress at that mass."""
    from .mission import drive_mission
    from .powertrain import Powertrain, mission_summary

    veh = design_vehicle(spec, vehicle, battery_capacity_kwh, generator_power_kw)
    mission = range_mission(spec)
    out: dict[str, Any] = {"mass_kg": veh.mass_kg}
    if thermostat:
        th = mission_summary(drive_mission(mission, Powertrain(veh, options, "thermostat")))
        out["thermostat"] = {k: th[k] for k in ("fuel_kg", "soc_min", "soc_final", "energy_balance_rel_error")} | {
            "trace_miss_s": th["trace_miss"]["time_s"]}
    if schedule is not None:
        pt = drive_mission(mission, Powertrain(veh, options, "schedule", schedule=schedule, soc_window=False))
        m = mission_summary(pt)
        out["optimal_replay"] = {k: m[k] for k in ("fuel_kg", "soc_min", "soc_final", "energy_balance_rel_error")}
    if spec.egress and egress:
        from ..egress import EgressSolver, parameter_vector
        from ..problems import load_problem

        problem = load_problem(spec.egress)
        ev = veh.replace(**problem.vehicle_overrides) if problem.vehicle_overrides else veh
        run = EgressSolver(problem, options).envelope(parameter_vector(ev, problem))
        out["egress"] = {"problem": problem.name, "stalled": run.stalled, "time_s": run.final_time_s}
    return out


def size_range(spec: RangeSpec, swarm: bool = True, progress: Any = None) -> dict[str, Any]:
    """The whole energy sizing: demand, gradient co-design, swarm, cross-evaluations and verification; returns
    the numbers of ``energy_sizing.json`` (and, under ``"_evals"``/``"_schedule"``, arrays for the report)."""
    say = progress or (lambda _msg: None)
    vehicle, options = spec.vehicle(), spec.options()
    t0 = time.perf_counter()
    demand = range_demand(spec, vehicle, options)
    say(f"demand: {demand.dt.size} steps, {demand.distance_km:.1f} km, egress peak {demand.egress_peak_W / 1e3:.2f} kW "
        f"({demand.build_s:.1f} s)")
    grad, res = size_gradient(spec, demand, vehicle)
    say(f"gradient: {grad.battery_capacity_kwh:.3f} kWh, {grad.generator_power_kw:.3f} kW, {grad.objective_kg:.3f} kg "
        f"({grad.seconds:.1f} s, {grad.details['iterations']} iterations)")
    # re-linearise the demand about the design's own mass and re-solve from the answer, until the full
    # simulator replays the schedule to the NLP's final SOC
    rounds: list[dict[str, Any]] = []
    for _ in range(RELINEARISE_ROUNDS):
        if grad.status != "optimal":
            break
        check = verify_design(spec, vehicle, options, grad.battery_capacity_kwh, grad.generator_power_kw,
                              res.generator_W, egress=False, thermostat=False)["optimal_replay"]
        gap = abs(check["soc_final"] - float(res.soc[-1]))
        rounds.append({"battery_capacity_kwh": grad.battery_capacity_kwh, "generator_power_kw": grad.generator_power_kw,
                       "objective_kg": grad.objective_kg, "replay_soc_final_gap": gap})
        if gap <= REPLAY_SOC_TOL:
            break
        centre = spec.component_mass_kg(grad.battery_capacity_kwh, grad.generator_power_kw) - spec.component_mass_kg(
            vehicle.battery_capacity_kwh, vehicle.generator_power_kw)
        egress_peak, egress_time = demand.egress_peak_W, demand.egress_time_s
        demand = range_demand(replace(spec, egress=None), vehicle, options, centre_kg=centre)
        demand.egress_peak_W, demand.egress_time_s = egress_peak, egress_time
        seconds = grad.seconds
        grad, res = size_gradient(spec, demand, vehicle)  # cold: from the last answer IPOPT took 4x the iterations
        grad.seconds += seconds
        say(f"re-linearised at {vehicle.mass_kg + centre:.1f} kg (replay gap {gap:.1e}): "
            f"{grad.battery_capacity_kwh:.4f} kWh, {grad.generator_power_kw:.4f} kW, {grad.objective_kg:.4f} kg")
    grad.details["relinearisation"] = rounds
    out: dict[str, Any] = {"name": spec.name, "model": spec.model,
                           "range": {"cycle": spec.cycle, "land_km": spec.land_km, "water_km": spec.water_km,
                                     "water_speed_kmh": spec.water_speed_kmh, "egress": spec.egress,
                                     "distance_km": demand.distance_km, "steps": int(demand.dt.size),
                                     "trace_miss_s": demand.trace_miss_s},
                           "egress_peak_kW": demand.egress_peak_W / 1e3, "bounds": spec.bounds,
                           "mass_model": spec.mass, "gradient": grad.as_dict(), "_schedule": res.generator_W}
    if grad.status != "optimal":
        out["status"] = "infeasible"
        return out
    if swarm:
        sw, evals = size_swarm(spec, demand, vehicle)
        say(f"swarm: {sw.battery_capacity_kwh:.3f} kWh, {sw.generator_power_kw:.3f} kW, {sw.objective_kg:.3f} kg "
            f"({sw.seconds:.1f} s, {sw.evaluations} evaluations)")
        out["swarm"] = sw.as_dict()
        out["_evals"] = evals
        # the same two designs under the other EMS: the swarm's design with the optimal schedule, the gradient's
        # under the thermostat
        fuel = optimal_fuel_at(spec, demand, vehicle, sw.battery_capacity_kwh, sw.generator_power_kw)
        out["swarm"]["optimal_ems_objective_kg"] = None if fuel is None else sw.component_mass_kg + fuel
        th = thermostat_run(demand, spec, vehicle, grad.battery_capacity_kwh, grad.generator_power_kw)
        out["gradient"]["thermostat"] = {"objective_kg": grad.component_mass_kg + th["fuel_kg"],
                                         "feasible": th["violation"] == 0.0, "soc_min": th["soc_min"],
                                         "violated": th["violated"]}
    out["verification"] = {"gradient": verify_design(spec, vehicle, options, grad.battery_capacity_kwh,
                                                     grad.generator_power_kw, res.generator_W)}
    v = out["verification"]["gradient"]
    v["optimal_replay"]["fuel_rel_error"] = abs(v["optimal_replay"]["fuel_kg"] - grad.fuel_kg) / max(grad.fuel_kg, 1e-9)
    v["optimal_replay"]["soc_final_error"] = abs(v["optimal_replay"]["soc_final"] - grad.details["soc_final"])
    if swarm:
        out["verification"]["swarm"] = verify_design(spec, vehicle, options, out["swarm"]["battery_capacity_kwh"],
                                                     out["swarm"]["generator_power_kw"])
    out["status"] = "optimal"
    out["timing_s"] = time.perf_counter() - t0
    return out
