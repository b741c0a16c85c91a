"""Sizing by co-design: the lightest motor, gearing and propeller that meet every requirement.

The design ``z`` (vehicle fields in their file units, plus ``low_gear_ratio`` with a two-speed
reduction) is shared by every requirement of a :class:`~hepsopt.sizing_spec.SizingSpec` in one NLP
(:class:`hepsopt.ocp.codesign.CoDesignNLP`): each transient requirement is an egress OCP whose
parameter vector follows the design (:meth:`Sizer.parameter_function`), the steady-state ones are
algebraic rows of the design (:meth:`Sizer.steady_rows`), built from the same physics functions the
simulator integrates. The motor's mass follows its torque and continuous rating
(:meth:`Sizer.motor_mass`) and the difference to the packaged motor enters every scenario's mass,
draft and buoyancy.

Nothing the NLP says is taken on trust (:meth:`Sizer.verify`): the design is written as a vehicle,
every transient requirement is re-solved by the ordinary :class:`~hepsopt.egress.EgressSolver` and
verified by simulation, every steady one is evaluated by simulation, and a coarse grid over two
design variables looks for a better feasible design (:meth:`Sizer.grid_check`).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from . import phases
from .egress import INFEASIBLE_STATUSES, EgressSolver, SolveResult, parameter_vector
from .egress import phases as egress_phases
from .errors import HepsoptError, InfeasibleError, InputError, SolverError
from .ocp import linear_solver
from .ocp.codesign import CoDesignNLP, CoDesignResult, DesignVariables, Scenario
from .ocp.solution import Solution
from .physics import propeller, thermal
from .physics.model_vehicle import effective_vehicle
from .physics.powertrain import PROPELLER_MOTOR_FIELDS, propeller_motor
from .simulate import simulate
from .sizing_spec import LOW_GEAR, Requirement, SizingSpec
from .vehicle import FIELDS, NAMES, Vehicle, load_vehicle

_KMH = 1.0 / 3.6
#: weight of each transient scenario's time (relative to its own scale) in the objective: picks, among
#: the designs of equal objective, the trajectories (and designs) that are fastest
TIE_BREAK = 1e-3
#: a requirement binds when its relative margin is at most this
BINDING_MARGIN = 1e-3
_FORCE, _OMEGA, _TORQUE_ROW, _POWER_ROW = 1.0e3, 1.0e3, 10.0, 1.0e3
_IPOPT = {"max_iter": 3000, "tol": 1e-9}


@dataclass
class RequirementResult:
    """A requirement's value at the sized design, its limit and relative margin (>= 0: met)."""

    name: str
    kind: str
    value: float
    limit: float
    unit: str
    margin: float
    binding: bool
    sense: str
    nlp_value: float = float("nan")
    check: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready."""
        return dataclasses.asdict(self)


@dataclass
class SizingResult:
    """Everything a sizing produced."""

    status: str
    objective: float
    objective_name: str
    design: dict[str, float]
    requirements: list[RequirementResult]
    verification: dict[str, Any]
    timing: dict[str, float]
    iterations: int
    vehicle: Vehicle | None = None
    resolves: dict[str, SolveResult] = field(default_factory=dict)
    grid: dict[str, Any] = field(default_factory=dict)
    pareto: list[dict[str, Any]] = field(default_factory=list)
    diagnosis: str = ""
    motor_mass_kg: float = float("nan")
    #: the packaged vehicle's motor by the same mass model (kg)
    packaged_motor_mass_kg: float = float("nan")
    #: the topology sized (``drivetrain`` model option) and its mass: the motors, their inverters and, with one
    #: motor, the propeller's power take-off (kg; :meth:`Sizer.drivetrain_mass`)
    drivetrain: str = ""
    drivetrain_mass_kg: float = float("nan")
    #: per machine: its mass (kg), peak torque (N*m), rated and peak power (kW)
    motors: dict[str, dict[str, float]] = field(default_factory=dict)
    codesign: CoDesignResult | None = None
    #: the co-design rounds' linear solvers and retries (:func:`hepsopt.ocp.linear_solver.record`, one
    #: "pass" a round); each re-solve's own record is in ``resolves``
    solver: dict[str, Any] = field(default_factory=dict)


class Sizer:
    """A sizing problem: the design map, the mass model, the requirement rows, the NLP and its checks."""

    def __init__(self, spec: SizingSpec, model: str | None = None):
        self.spec = spec
        self.model = model or spec.model
        from .physics.options import model_options

        self.options = model_options(self.model)
        if spec.drivetrain:
            self.options = self.options.replace(drivetrain=spec.drivetrain)
        self.two_motors = self.options.drivetrain == "two_motors"
        if not self.two_motors:  # the propeller motor's fields mean nothing to one motor: not design variables
            spec = dataclasses.replace(spec, design=tuple(b for b in spec.design
                                                          if b.name not in PROPELLER_MOTOR_FIELDS))
            self.spec = spec
        self.base = load_vehicle(spec.vehicle_path, spec.vehicle_overrides or None)
        self.names = spec.design_names
        lower = np.array([b.lower for b in spec.design])
        upper = np.array([b.upper for b in spec.design])
        scale = np.array([b.scale if math.isfinite(b.scale) else max(abs(b.lower), abs(b.upper)) for b in spec.design])
        self.design = DesignVariables(self.names, lower, upper, np.maximum(scale, 1e-6))
        self.start = np.array([b.start for b in spec.design])
        self.eps = 1e-3
        self._solvers: dict[str, EgressSolver] = {}
        self.base_motor_mass_kg = float(self.motor_mass(self.start * 0.0, at_base=True))

    # --- the design map ---------------------------------------------------------------------------
    def value(self, z: Any, name: str, base: Vehicle | None = None) -> Any:
        """The value of a vehicle field (or the low gear) at design ``z``: the design's or the base's."""
        if name in self.names:
            return z[self.names.index(name)]
        if name == LOW_GEAR:
            return self.value(z, "wheel_gear_ratio", base)
        return getattr(base or self.base, name)

    def machine_mass(self, torque_nm: Any, rated_kw: Any) -> Any:
        """One motor's mass (kg): base + T_max / specific torque + P_rated / specific power."""
        mm = self.spec.mass_model
        return mm["motor_base_kg"] + torque_nm / mm["specific_torque_nm_per_kg"] + rated_kw / mm[
            "specific_power_kw_per_kg"]

    def motor_masses(self, z: Any) -> dict[str, Any]:
        """The mass (kg) of each motor at design ``z``: the (wheel) motor, with the shift with two speeds, and with
        ``drivetrain = two_motors`` the propeller motor."""
        shift = self.spec.mass_model["shift_mass_kg"] if self.spec.two_speed else 0.0
        out = {"motor": self.machine_mass(self.value(z, "max_torque_nm"), self.value(z, "rated_power_kw")) + shift}
        if self.two_motors:
            out["propeller_motor"] = self.machine_mass(self.value(z, "propeller_motor_max_torque_nm"),
                                                       self.value(z, "propeller_motor_rated_power_kw"))
        return out

    def motor_mass(self, z: Any, at_base: bool = False) -> Any:
        """Motor mass (kg) at design ``z``, the motors' with two (:meth:`motor_masses`); with ``at_base`` the
        packaged vehicle's one motor."""
        if at_base:
            return self.machine_mass(self.base.max_torque_nm, self.base.rated_power_kw)
        return sum(self.motor_masses(z).values())

    def drivetrain_mass(self, z: Any, at_base: bool = False) -> Any:
        """The drivetrain's mass (kg): the motors, an inverter each (``inverter_mass_kg``) and, with one motor
        (the packaged vehicle's), the propeller's power take-off (``pto_mass_kg``: its clutch, stage and angle
        drive); a propeller motor drives its propeller through its own reduction, taken in its base mass."""
        mm = self.spec.mass_model
        two = self.two_motors and not at_base
        return (self.motor_mass(z, at_base) + mm["inverter_mass_kg"] * (2 if two else 1)
                + (0.0 if two else mm["pto_mass_kg"]))

    def mass_delta(self, z: Any) -> Any:
        """Change of the gross (and curb) mass at design ``z`` against the packaged drivetrain (kg): with one motor
        its motor's change; with two, the second motor and inverter less the power take-off too."""
        return self.drivetrain_mass(z) - self.drivetrain_mass(z, at_base=True)

    def scenario_base(self, req: Requirement) -> Vehicle:
        """The vehicle of a requirement before the design: the base, its problem's and its own overrides."""
        over: dict[str, float] = {}
        if req.problem is not None:
            over.update(req.problem.vehicle_overrides)
        over.update(req.vehicle_overrides)
        veh = self.base.replace(**over) if over else self.base
        if veh.curb_mass_kg > veh.mass_kg:
            veh = veh.replace(curb_mass_kg=veh.mass_kg)
        return veh

    def vehicle_vector(self, z: Any, req: Requirement | None, q: Any = None) -> list[Any]:
        """The vehicle fields (schema order) of a requirement at design ``z``; ``q``: the scenario's base
        vehicle vector (default: :meth:`scenario_base`, numeric)."""
        base = self.scenario_base(req) if req is not None else self.base
        if q is None:
            q = base.to_vector()
        low = req is not None and req.gear == "low" and self.spec.two_speed
        out = []
        dm = self.mass_delta(z)
        for i, name in enumerate(NAMES):
            if name == "wheel_gear_ratio" and low:
                out.append(z[self.names.index(LOW_GEAR)])
            elif name in self.names:
                out.append(z[self.names.index(name)])
            elif name in ("mass_kg", "curb_mass_kg"):
                out.append(q[i] + dm)
            else:
                out.append(q[i])
        return out

    def vehicle(self, z: np.ndarray, req: Requirement | None = None) -> Vehicle:
        """The numeric vehicle of a requirement (or the road vehicle) at design ``z``."""
        values = [float(v) for v in self.vehicle_vector(np.asarray(z, float), req)]
        return effective_vehicle(Vehicle.from_vector(values), self.options)

    def parameter_function(self, req: Requirement) -> ca.Function:
        """``p(z, q)``: the egress NLP's parameter vector of a transient requirement at design ``z``, from
        its base parameter vector ``q`` (:func:`hepsopt.egress.parameter_vector`)."""
        z = ca.MX.sym("z", len(self.names))
        q = ca.MX.sym("q", len(egress_phases.PARAMETER_NAMES))
        veh = self.vehicle_vector(z, req, q)
        p = ca.vertcat(*veh, q[len(NAMES):])
        return ca.Function(f"design_{req.name}", [z, q], [p])

    # --- steady-state requirements ------------------------------------------------------------------
    def _powered(self, veh: Vehicle, req: Requirement) -> Vehicle:
        """The vehicle with the power the requirement runs on (``power = rated``: the continuous rating)."""
        if req.values.get("power", "rated") == "rated":
            return dataclasses.replace(veh, peak_power_kw=veh.rated_power_kw,
                                       propeller_motor_peak_power_kw=veh.propeller_motor_rated_power_kw)
        return veh

    def steady_rows(self, z: Any, req: Requirement) -> list[tuple[str, Any, float]]:
        """The rows ``(label, expression >= 0 when met, scale)`` of a steady-state requirement at ``z``."""
        veh = effective_vehicle(Vehicle.from_vector(self.vehicle_vector(z, req)), self.options)
        powered = self._powered(veh, req)
        opts, eps = self.options, self.eps
        v_req = req.values.get("min_speed_kmh", req.values.get("speed_kmh", req.values.get("to_speed_kmh", 0.0)))
        v = float(v_req) * _KMH
        rows: list[tuple[str, Any, float]] = []
        if req.kind == "top_speed_water":
            machine = propeller_motor(powered) if self.two_motors else powered  # the motor that turns the propeller
            resistance = phases.water_forces(v, 0.0, veh, opts)["R_T"]
            if opts.propeller_thrust == "open_water":
                return self.water_rows(v, resistance / phases.water_immersion(veh, opts), machine)
            thrust = phases.water_envelope(v, machine, opts, eps)["thrust"]
            return [("thrust - resistance", (thrust - resistance) / 100.0, 100.0)]
        if req.kind == "acceleration":
            return [("time", self.acceleration_time(veh, v), 1.0)]
        grade = math.atan(float(req.values.get("grade_percent", 0.0)) / 100.0)
        f = phases.land_forces(v, 0.0, veh, grade, opts)
        force = phases.land_envelope(v, powered, grade, opts, eps)
        rows.append(("wheel force - resistance", (force - f["F_f"] - f["F_w"] - f["F_i"]) / _FORCE, _FORCE))
        omega = v * veh.wheel_gear_ratio / veh.wheel_radius_m
        rows.append(("max motor speed - motor speed", (veh.max_speed_rad_s - omega) / _OMEGA, _OMEGA))
        return rows

    @staticmethod
    def water_rows(v: float, thrust_N: Any, machine: Any) -> list[tuple[str, Any, float]]:  # noqa: N803
        """The rows of a steady speed ``v`` (m/s) in water on the open-water propeller: the propeller speed whose
        net thrust is ``thrust_N`` (the resistance over the immersed share) within the motor's top speed, its
        torque within the motor's and its power within the motor's (``machine``: the vehicle whose motor turns the
        propeller). Each row smooth (the envelope's min() of the three, binding at once at a mass-optimal motor,
        stalled IPOPT at that corner: the water speed of a propeller motor)."""
        eta, g_w = machine.driveline_efficiency, machine.propeller_gear_ratio
        n = propeller.speed_from_thrust(thrust_N, v, machine)
        omega = 2.0 * math.pi * g_w * n
        torque = propeller.torque_from_speed(n, v, machine) / (eta * g_w)
        return [("max motor speed - motor speed", (machine.max_speed_rad_s - omega) / _OMEGA, _OMEGA),
                ("max motor torque - motor torque", (machine.max_torque_nm - torque) / _TORQUE_ROW, _TORQUE_ROW),
                ("motor power - shaft power", (machine.peak_power_W - torque * omega) / _POWER_ROW, _POWER_ROW)]

    def acceleration_time(self, veh: Any, v_end: float, nodes: int = 24) -> Any:
        """Time (s) from rest to ``v_end`` (m/s) on a level road at full envelope (peak power): the
        minimum time, since the largest acceleration at every speed is optimal. The integral of
        m_eff / (F_wheel - F_res) over the speed, split where the wheel force turns from its torque (or
        adhesion) cap to the power hyperbola, each part by Gauss-Legendre quadrature."""
        opts, eps = self.options, self.eps
        f_low = phases.land_envelope(1e-3, veh, 0.0, opts, eps)  # the cap (torque or adhesion)
        v_corner = veh.driveline_efficiency * veh.peak_power_W / f_low
        v_split = 0.5 * (v_corner + v_end - ca.sqrt((v_corner - v_end) ** 2 + 1e-8))
        x, w = np.polynomial.legendre.leggauss(nodes)
        m_eff = veh.rotating_mass_factor * veh.mass_kg
        total = 0.0
        for lo, hi in ((0.0, v_split), (v_split, v_end)):
            half = 0.5 * (hi - lo)
            for xi, wi in zip(x, w, strict=True):
                v = lo + half * (xi + 1.0)
                f = phases.land_forces(v, 0.0, veh, 0.0, opts)
                net = phases.land_envelope(v, veh, 0.0, opts, eps) - f["F_f"] - f["F_w"]
                total = total + wi * half * m_eff / net
        return total

    # --- the NLP ----------------------------------------------------------------------------------
    def limit(self, req: Requirement) -> float:
        """The bound of a transient or acceleration requirement's time (s): its own, and the peak duration
        where nothing else limits the peak (the acceleration's quadrature; a transient one without the
        winding temperature, ``motor_thermal = unlimited``)."""
        own = float(req.values.get("max_time_s", math.inf))
        uses_peak = req.kind == "acceleration" or (req.kind == "transient" and self.options.motor_thermal != "winding")
        return min(own, self.spec.mass_model["peak_duration_s"]) if uses_peak else own

    def _objective(self, z: Any, m: Any, transient: list[Requirement]) -> Any:
        spec = self.spec
        if spec.objective == "rated_power":
            return self.value(z, "rated_power_kw")
        f = self.motor_mass(z)
        if spec.objective == "weighted":
            k = [r.name for r in transient].index(spec.weighted_requirement)
            f = f + spec.time_weight_kg_per_s * m[k]
        return f

    def objective_value(self, z: np.ndarray, times: Any, transient: list[Requirement]) -> float:
        """The objective at a numeric design and the transient requirements' times (s)."""
        return float(self._objective(ca.DM(np.asarray(z, float)), ca.DM(np.asarray(times, float)), transient))

    def _rows(self, z: Any, m: Any, transient: list[Requirement], relaxed: tuple[str, ...] = ()
              ) -> tuple[list[Any], list[float], list[float], list[str]]:
        """The design rows: per requirement, and the motor's own (peak >= rated, overload ratio)."""
        exprs, lo, hi, owners = [], [], [], []
        for k, req in enumerate(transient):
            exprs.append(m[k])
            lo.append(-np.inf)
            hi.append(self.limit(req))
            owners.append(req.name)
        for req in self.spec.requirements:
            if req.kind == "transient":
                continue
            for _label, expr, _ in self.steady_rows(z, req):
                exprs.append(expr)
                if req.kind == "acceleration":
                    lo.append(-np.inf)
                    hi.append(self.limit(req))
                else:
                    lo.append(0.0)
                    hi.append(np.inf)
                owners.append(req.name)
        peak, rated = self.value(z, "peak_power_kw"), self.value(z, "rated_power_kw")
        if "peak_power_kw" in self.names or "rated_power_kw" in self.names:
            exprs += [(peak - rated) / 10.0, (self.spec.mass_model["overload_ratio_max"] * rated - peak) / 10.0]
            lo += [0.0, 0.0]
            hi += [np.inf, np.inf]
            owners += ["motor: peak >= rated", "motor: peak <= overload ratio x rated"]
            if self.options.motor_thermal == "winding":
                # the peak must last peak_duration_s from the initial winding and housing temperatures
                motor = Vehicle.from_vector(self.vehicle_vector(z, None))
                exprs.append(thermal.peak_margin(self.spec.mass_model["peak_duration_s"], motor))
                lo.append(0.0)
                hi.append(np.inf)
                owners.append("motor: peak lasts peak_duration_s (winding temperature)")
        if self.two_motors:  # the propeller motor's own rows
            e, lo_p, hi_p, own = self.propeller_motor_rows(z)
            exprs, lo, hi, owners = exprs + e, lo + lo_p, hi + hi_p, owners + own
        for i, owner in enumerate(owners):
            if owner in relaxed:
                lo[i], hi[i] = -np.inf, np.inf
        return exprs, lo, hi, owners

    def propeller_motor_rows(self, z: Any) -> tuple[list[Any], list[float], list[float], list[str]]:
        """The propeller motor's rows (``two_motors``): peak >= rated, the overload ratio and, with the winding
        model, the peak lasting ``peak_duration_s``."""
        peak, rated = self.value(z, "propeller_motor_peak_power_kw"), self.value(z, "propeller_motor_rated_power_kw")
        mm = self.spec.mass_model
        exprs = [(peak - rated) / 10.0, (mm["overload_ratio_max"] * rated - peak) / 10.0]
        owners = ["propeller motor: peak >= rated", "propeller motor: peak <= overload ratio x rated"]
        if self.options.motor_thermal == "winding":
            machine = propeller_motor(Vehicle.from_vector(self.vehicle_vector(z, None)))
            exprs.append(thermal.peak_margin(mm["peak_duration_s"], machine))
            owners.append("propeller motor: peak lasts peak_duration_s (winding temperature)")
        return exprs, [0.0] * len(exprs), [np.inf] * len(exprs), owners

    def _solver(self, req: Requirement) -> EgressSolver:
        if req.name not in self._solvers:
            assert req.problem is not None
            self._solvers[req.name] = EgressSolver(req.problem, self.options)
        return self._solvers[req.name]

    def resolve(self, req: Requirement, z: np.ndarray, guess: Solution | None = None) -> SolveResult:
        """The ordinary minimum-time solve (refined and verified) of a transient requirement at design ``z``,
        from the envelope law or from ``guess`` (a trajectory of the co-design: near the edge of feasibility
        the optimal control climbs where the envelope law stalls)."""
        return self._solver(req).solve(self.vehicle(z, req), req.problem, guess=guess)

    def _guess(self, transient: list[Requirement]) -> tuple[np.ndarray, list[SolveResult]]:
        """Solve every transient requirement at the start design, else at the most capable one (every
        design variable at its upper bound); an InfeasibleError names the one no design can meet."""
        tried = [self.start, self.design.upper.copy()]
        results: list[SolveResult] = []
        z_used = self.start
        for req in transient:
            last: HepsoptError | None = None
            for z in tried:
                try:
                    self._solver(req).check_geometry(self.vehicle(z, req), req.problem)
                    results.append(self.resolve(req, z))
                    if z is not tried[0]:
                        z_used = tried[1]
                    break
                except (InfeasibleError, SolverError, InputError) as exc:
                    last = exc
            else:
                if isinstance(last, InputError):
                    raise last
                up = ", ".join(f"{n} = {u:g}" for n, u in zip(self.names, self.design.upper, strict=True))
                raise InfeasibleError(f"infeasible: requirement '{req.name}' fails even at the most capable design "
                                      f"within the bounds ({up}): {str(last).removeprefix('infeasible: ')}")
        return z_used, results

    def unreachable_steady(self, say: Any = None) -> str | None:
        """Before the co-design NLP: for each steady requirement (a top speed, a gradeability) the start
        design misses, the design within the bounds that meets its rows best (max t s.t. every row >= t: a
        small NLP of the design alone, well under a second). The rows are the co-design NLP's own, so where
        even that design leaves one below zero (by more than 1 % of its scale) no design meets the
        requirement: a diagnosis naming it and that row's best value; else None."""
        for req in self.spec.requirements:
            if req.kind in ("transient", "acceleration"):
                continue
            value, limit, unit, sense = self.steady_value(self.start, req)
            if sense != "min" or value >= limit:
                continue
            zs, t = ca.MX.sym("z", len(self.names)), ca.MX.sym("t")
            rows = self.steady_rows(zs * ca.DM(self.design.scale), req)
            if not rows:
                continue
            exprs = ca.vertcat(*[expr for _, expr, _ in rows])
            solver = ca.nlpsol("steady_best", "ipopt", {"x": ca.vertcat(zs, t), "f": -t, "g": exprs - t},
                               {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": 500}, "print_time": False,
                                "error_on_fail": False})
            scale = self.design.scale
            res = solver(x0=np.append(self.start / scale, 0.0), lbx=np.append(self.design.lower / scale, -np.inf),
                         ubx=np.append(self.design.upper / scale, np.inf), lbg=0.0, ubg=np.inf)
            if not solver.stats().get("success"):
                continue
            x = np.asarray(res["x"]).ravel()
            best, worst = x[:-1] * scale, float(x[-1])
            if say:
                say(f"requirement '{req.name}': {value:.4g} {unit} at the start design; its rows within the bounds "
                    f"at best {worst:+.3g} (>= 0 to meet it)")
            if worst < -1e-2:
                values = np.asarray(ca.Function("rows", [zs], [exprs])(best / scale)).ravel()
                k = int(np.argmin(values))
                label, _, row_scale = rows[k]
                row_unit = ("N" if ("force" in label or "thrust" in label) else "N*m" if "torque" in label
                            else "W" if "power" in label else "rad/s")
                at = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, best, strict=True))
                return (f"infeasible: requirement '{req.name}' needs {limit:g} {unit}, but no design within the "
                        f"bounds meets it: at best {label} = {values[k] * row_scale:.4g} {row_unit} there (at {at}); "
                        "widen the design bounds or relax the requirement")
        return None

    def unreachable(self, transient: list[Requirement], results: list[SolveResult], z0: np.ndarray,
                    say: Any = None) -> str | None:
        """Before the co-design NLP: for each transient requirement the start design misses, the least time
        any design within the bounds reaches (the requirement's own time as the objective of one co-design
        scenario, no other row: seconds); a diagnosis naming the first whose least time is more than 1 % above
        its limit, or None. (Without it the co-design NLP spent up to 3000 iterations, 16 minutes, finding that out.)"""
        for req, res in zip(transient, results, strict=True):
            limit = self.limit(req)
            if not math.isfinite(limit) or res.final_time_s <= limit:
                continue
            t1 = time.perf_counter()
            solver = res.extras.get("solver") or self._solver(req)
            scenario = Scenario(req.name, solver._ocp(), res.extras["transcription"].meshes,
                                self.parameter_function(req), weight=0.0)
            z, m = ca.MX.sym("z", len(self.names)), ca.MX.sym("m", 1)
            nlp = CoDesignNLP(self.design, [scenario], ca.Function("least_time", [z, m], [m[0]]),
                              ca.Function("none", [z, m], [ca.MX(0, 1)]), _IPOPT, np.zeros(0), np.zeros(0))
            best = nlp.solve(self._q([req]), z0, [res.solution], objective_scale=max(res.final_time_s, 1e-3))
            self._rounds.append(best.attempts)
            least = float(best.metrics[0]) if best.success else float("nan")
            if say:
                say(f"requirement '{req.name}': {res.final_time_s:.4g} s at the start design, least time within "
                    f"the bounds {least:.4g} s ({best.status}, {time.perf_counter() - t1:.1f} s); limit {limit:g} s")
            # a margin of 1 %: the least time is on the start design's mesh, not refined for its own design
            if best.success and least > limit * 1.01:
                at = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, best.design, strict=True))
                return (f"infeasible: requirement '{req.name}' needs {limit:g} s, but the least time any design "
                        f"within the bounds reaches is {least:.4g} s (IPOPT's optimum from the start design, at "
                        f"{at}): widen the design bounds or relax the requirement")
        return None

    def build(self, transient: list[Requirement], results: list[SolveResult], relaxed: tuple[str, ...] = ()
              ) -> tuple[CoDesignNLP, list[str]]:
        """The co-design NLP on the meshes (and at the scales) of the solves ``results``."""
        scenarios = []
        for req, res in zip(transient, results, strict=True):
            solver = res.extras.get("solver") or self._solver(req)  # the one that solved it (thermal bound or not)
            ocp = solver._ocp()
            meshes = res.extras["transcription"].meshes
            scenarios.append(Scenario(req.name, ocp, meshes, self.parameter_function(req), weight=TIE_BREAK))
        z = ca.MX.sym("z", len(self.names))
        m = ca.MX.sym("m", len(transient))
        exprs, lo, hi, owners = self._rows(z, m, transient, relaxed)
        objective = ca.Function("objective", [z, m], [self._objective(z, m, transient)])
        rows = ca.Function("rows", [z, m], [ca.vertcat(*exprs)])
        return CoDesignNLP(self.design, scenarios, objective, rows, _IPOPT, np.array(lo), np.array(hi)), owners

    def _q(self, transient: list[Requirement]) -> list[np.ndarray]:
        return [parameter_vector(self.scenario_base(r), r.problem) for r in transient]

    def solve_design(self, nlp: CoDesignNLP, transient: list[Requirement], z0: np.ndarray,
                     results: list[SolveResult], upper_override: dict[int, float] | None = None,
                     warm_from: CoDesignResult | None = None, scale: float | None = None) -> CoDesignResult:
        """Solve the co-design NLP from a design and a solution per scenario (or warm from a result)."""
        hi = nlp.constraint_ub.copy()
        for i, v in (upper_override or {}).items():
            hi[i] = v
        f0 = scale if scale is not None else max(abs(self.objective_value(
            z0, [r.final_time_s for r in results], transient)), 1e-3)
        return nlp.solve(self._q(transient), z0, [r.solution for r in results], nlp.constraint_lb, hi, f0,
                         warm_from=warm_from)

    # --- the whole sizing ---------------------------------------------------------------------------
    def run(self, pareto: int = 0, grid: bool = True, progress: Any = None) -> SizingResult:
        """Size, verify, check on a grid and (``pareto`` > 1) trace the front; see the module docstring."""
        self._rounds: list[list[dict[str, Any]]] = []
        result = self._run(pareto, grid, progress)
        result.solver = linear_solver.record(self._rounds)
        return result

    def _run(self, pareto: int, grid: bool, progress: Any) -> SizingResult:
        say = progress or (lambda _msg: None)
        timing: dict[str, float] = {}
        t0 = time.perf_counter()
        transient = [r for r in self.spec.requirements if r.kind == "transient"]
        try:
            z0, results = self._guess(transient)
        except InfeasibleError as exc:
            timing["total_s"] = time.perf_counter() - t0
            return SizingResult(status="infeasible", objective=float("nan"), objective_name=self.spec.objective,
                                design={}, requirements=[], verification={}, timing=timing, iterations=0,
                                diagnosis=str(exc))
        timing["guess_s"] = time.perf_counter() - t0
        say(f"start design solved ({len(transient)} transient requirements) in {timing['guess_s']:.1f} s")
        unmet = self.unreachable_steady(say) or self.unreachable(transient, results, z0, say)
        if unmet:
            timing["total_s"] = time.perf_counter() - t0
            return SizingResult(status="infeasible", objective=float("nan"), objective_name=self.spec.objective,
                                design={}, requirements=[], verification={}, timing=timing, iterations=0,
                                diagnosis=unmet)
        build_s = solve_s = resolve_s = 0.0
        iterations = 0
        res: CoDesignResult | None = None
        nlp = owners = None
        for round_no in range(3):
            t1 = time.perf_counter()
            nlp, owners = self.build(transient, results)
            build_s += time.perf_counter() - t1
            res = self.solve_design(nlp, transient, z0, results)
            self._rounds.append(res.attempts)
            solve_s += res.solve_s
            iterations += res.iterations
            say(f"co-design round {round_no + 1}: {res.status} after {res.iterations} iterations, objective "
                f"{res.objective:.6g}")
            if not res.success:
                break
            z0 = res.design
            t_re = time.perf_counter()
            try:
                new = [self.resolve(r, z0, sol) for r, sol in zip(transient, res.solutions, strict=True)]
            except (InfeasibleError, SolverError) as exc:
                timing["total_s"] = time.perf_counter() - t0
                design = ", ".join(f"{n} = {v:.5g}" for n, v in zip(self.names, z0, strict=True))
                return SizingResult(status="failed", objective=res.objective, objective_name=self.spec.objective,
                                    design=dict(zip(self.names, map(float, z0), strict=True)), requirements=[],
                                    verification={"resolve_error": str(exc)}, timing=timing, iterations=iterations,
                                    diagnosis=f"the co-design optimum ({design}) fails the independent re-solve: "
                                              f"{exc}", codesign=res)
            resolve_s += time.perf_counter() - t_re
            # done when every transient requirement is re-solved to its co-design value, or is slack (its
            # trajectory then does not shape the design)
            close = all(abs(n.final_time_s - m) <= 1e-4 * max(m, 1.0) or n.final_time_s < 0.999 * self.limit(r)
                        for n, m, r in zip(new, res.metrics, transient, strict=True))
            same_mesh = all(n.extras["transcription"].meshes[0].intervals == r.extras["transcription"].meshes[0]
                            .intervals for n, r in zip(new, results, strict=True))
            results = new
            if close or (same_mesh and round_no > 0):
                break
        timing["build_s"], timing["solve_s"], timing["resolve_s"] = build_s, solve_s, resolve_s
        assert res is not None and nlp is not None and owners is not None
        if not res.success:
            infeasible = res.status in INFEASIBLE_STATUSES
            diagnosis = self.diagnose(transient, results, z0) if infeasible else (
                f"the co-design NLP did not converge: IPOPT {res.status} after {res.iterations} iterations")
            timing["total_s"] = time.perf_counter() - t0
            return SizingResult(status="infeasible" if infeasible else "failed", objective=float("nan"),
                                objective_name=self.spec.objective,
                                design={}, requirements=[], verification={}, timing=timing, iterations=iterations,
                                diagnosis=diagnosis, codesign=res)
        z = res.design
        t2 = time.perf_counter()
        reqs, verification = self.verify(z, transient, results, res, owners)
        timing["verify_s"] = time.perf_counter() - t2
        out = SizingResult(status="optimal", objective=res.objective, objective_name=self.spec.objective,
                           design=dict(zip(self.names, map(float, z), strict=True)), requirements=reqs,
                           verification=verification, timing=timing, iterations=iterations,
                           vehicle=self.vehicle(z), resolves=dict(zip([r.name for r in transient], results,
                                                                      strict=True)),
                           motor_mass_kg=float(self.motor_mass(z)), packaged_motor_mass_kg=self.base_motor_mass_kg,
                           codesign=res, drivetrain=self.options.drivetrain,
                           drivetrain_mass_kg=float(self.drivetrain_mass(z)), motors=self.machines(z))
        if grid:
            t3 = time.perf_counter()
            out.grid = self.grid_check(z, res.objective, transient, [r.solution for r in results])
            timing["grid_s"] = time.perf_counter() - t3
            say(f"grid check: {out.grid['evaluated']} designs evaluated, best feasible objective "
                f"{out.grid['best_objective']:.6g} (sized {res.objective:.6g})")
        if pareto > 1:
            t4 = time.perf_counter()
            out.pareto = self.pareto(pareto, nlp, transient, results, res, owners)
            timing["pareto_s"] = time.perf_counter() - t4
        timing["total_s"] = time.perf_counter() - t0
        return out

    def machines(self, z: np.ndarray) -> dict[str, dict[str, float]]:
        """Each motor at design ``z``: mass (kg), peak torque (N*m), rated and peak power (kW), top speed (rpm)."""
        veh = self.vehicle(z)
        views = {"motor": veh, **({"propeller_motor": propeller_motor(veh)} if self.two_motors else {})}
        return {name: {"mass_kg": float(mass), "max_torque_nm": float(views[name].max_torque_nm),
                       "rated_power_kw": float(views[name].rated_power_kw),
                       "peak_power_kw": float(views[name].peak_power_kw),
                       "max_speed_rpm": float(views[name].max_speed_rpm)}
                for name, mass in self.motor_masses(np.asarray(z, float)).items()}

    def operating_points(self, z: np.ndarray) -> dict[str, tuple[float, float]]:
        """(motor speed rad/s, motor torque N*m) of every steady requirement held exactly at its limit."""
        pts: dict[str, tuple[float, float]] = {}
        for req in self.spec.requirements:
            veh = self.vehicle(z, req)
            eta, g, r = veh.driveline_efficiency, veh.wheel_gear_ratio, veh.wheel_radius_m
            if req.kind in ("top_speed_land", "gradeability"):
                v = float(req.values.get("min_speed_kmh", req.values.get("speed_kmh"))) * _KMH
                grade = math.atan(float(req.values.get("grade_percent", 0.0)) / 100.0)
                f = phases.land_forces(v, 0.0, veh, grade, self.options)
                force = float(f["F_f"] + f["F_w"] + f["F_i"])
                pts[req.name] = (v * g / r, force * r / (eta * g))
            elif (req.kind == "top_speed_water" and self.options.propeller_thrust == "open_water"
                  and not self.two_motors):  # the propeller motor's point is not on this motor's map
                v = float(req.values["min_speed_kmh"]) * _KMH
                resistance = float(phases.water_forces(v, 0.0, veh, self.options)["R_T"])
                share = float(phases.water_immersion(veh, self.options))

                def excess(n: float, v: float = v, veh: Vehicle = veh, share: float = share,
                           resistance: float = resistance) -> float:
                    return float(share * propeller.open_water_thrust(n, v, veh)) - resistance
                try:
                    n = brentq(excess, 1e-3, 500.0)
                except ValueError:
                    continue
                gw = veh.propeller_gear_ratio
                pts[req.name] = (2.0 * math.pi * gw * n, float(propeller.torque_from_speed(n, v, veh)) / (eta * gw))
        return pts

    # --- checks -------------------------------------------------------------------------------------
    def steady_value(self, z: np.ndarray, req: Requirement) -> tuple[float, float, str, str]:
        """(value, limit, unit, sense) of a steady requirement at ``z``, by simulation."""
        veh = self.vehicle(z, req)
        powered = self._powered(veh, req)
        opts = self.options
        if req.kind == "top_speed_land":
            v_limit = float(req.values["min_speed_kmh"]) * _KMH
            tr = simulate("land", powered, opts, v0=0.5 * v_limit, t_end=900.0, n_out=50)
            v_motor = veh.max_speed_rad_s * veh.wheel_radius_m / veh.wheel_gear_ratio
            return min(float(tr.v[-1]), v_motor) / _KMH, float(req.values["min_speed_kmh"]), "km/h", "min"
        if req.kind == "top_speed_water":
            v_limit = float(req.values["min_speed_kmh"]) * _KMH
            tr = simulate("water", powered, opts, v0=0.5 * v_limit, t_end=900.0, n_out=50)
            return float(tr.v[-1]) / _KMH, float(req.values["min_speed_kmh"]), "km/h", "min"
        if req.kind == "acceleration":
            v_end = float(req.values["to_speed_kmh"]) * _KMH
            tr = simulate("land", powered, opts, v0=0.0, t_end=600.0, v_target=v_end, n_out=50)
            value = float(tr.t[-1]) if tr.status == "target_speed" else math.inf
            return value, self.limit(req), "s", "max"
        # gradeability: the steepest grade held at the speed (bisection of the net force), checked by
        # simulating the required grade from that speed
        v = float(req.values["speed_kmh"]) * _KMH

        def net(grade: float) -> float:
            f = phases.land_forces(v, 0.0, veh, grade, opts)
            return float(phases.land_envelope(v, powered, grade, opts) - f["F_f"] - f["F_w"] - f["F_i"])
        grade_max = brentq(net, 0.0, math.radians(60.0)) if net(0.0) > 0 and net(math.radians(60.0)) < 0 else 0.0
        return 100.0 * math.tan(grade_max), float(req.values["grade_percent"]), "%", "min"

    def verify(self, z: np.ndarray, transient: list[Requirement], results: list[SolveResult],
               res: CoDesignResult, owners: list[str]) -> tuple[list[RequirementResult], dict[str, Any]]:
        """Every requirement at the sized design by the ordinary solve and by simulation."""
        out: list[RequirementResult] = []
        checks: dict[str, Any] = {}
        for k, (req, r) in enumerate(zip(transient, results, strict=True)):
            limit = self.limit(req)
            margin = (limit - r.final_time_s) / limit if math.isfinite(limit) else math.inf
            ver = r.verification.get("max_rel_error", float("nan"))
            out.append(RequirementResult(req.name, req.kind, r.final_time_s, limit, "s", margin,
                                         margin <= BINDING_MARGIN, "max", float(res.metrics[k]),
                                         f"re-solved ({r.collocation_error:.1e} collocation error), replayed "
                                         f"({ver:.1e})"))
            checks[req.name] = {"resolved_time_s": r.final_time_s, "codesign_time_s": float(res.metrics[k]),
                                "replay_rel_error": ver, "collocation_error": r.collocation_error,
                                "replayed_time_s": r.verification.get("replayed_final_time_s")}
        for req in self.spec.requirements:
            if req.kind == "transient":
                continue
            value, limit, unit, sense = self.steady_value(z, req)
            margin = (value - limit) / limit if sense == "min" else (limit - value) / limit
            row = [i for i, o in enumerate(owners) if o == req.name]
            nlp_value = float("nan")
            if req.kind == "acceleration" and row:
                nlp_value = float(res.constraints[row[0]])
            check = "simulated" if req.kind != "gradeability" else "net force bisected"
            if req.kind == "gradeability":
                veh = self.vehicle(z, req)
                v = float(req.values["speed_kmh"]) * _KMH
                grade = math.atan(limit / 100.0)
                tr = simulate("land", self._powered(veh, req), self.options, angle_rad=grade, v0=v, t_end=30.0,
                              n_out=20)
                drop = max(0.0, 1.0 - float(tr.v[-1]) / v)
                held = drop <= 1e-4
                check += (f"; simulated 30 s on {limit:g} % from {req.values['speed_kmh']:g} km/h: "
                          + ("holds the speed" if held else "slows down") + f" (speed lost {100 * drop:.2g} %)")
                checks[req.name] = {"held_in_simulation": held, "speed_lost_rel": drop}
            out.append(RequirementResult(req.name, req.kind, value, limit, unit, margin, margin <= BINDING_MARGIN,
                                         sense, nlp_value, check))
        worst = min((r.margin for r in out), default=math.inf)
        checks["worst_margin"] = worst
        checks["all_met"] = bool(worst >= -1e-4)
        checks["binding"] = [r.name for r in out if r.binding]
        return out, checks

    def feasible(self, z: np.ndarray, transient: list[Requirement], guesses: list[Solution] | None = None
                 ) -> tuple[bool, str]:
        """Whether design ``z`` meets every requirement, by the ordinary solves (from the envelope law, then
        from ``guesses`` when it stalls) and simulation."""
        for req in self.spec.requirements:
            if req.kind == "transient":
                continue
            value, limit, _, sense = self.steady_value(z, req)
            margin = (value - limit) / limit if sense == "min" else (limit - value) / limit
            if margin < -1e-6:
                return False, f"{req.name} ({value:.4g} against {limit:.4g})"
        vals = dict(zip(self.names, z, strict=True))
        if "peak_power_kw" in vals or "rated_power_kw" in vals:
            peak = vals.get("peak_power_kw", self.base.peak_power_kw)
            rated = vals.get("rated_power_kw", self.base.rated_power_kw)
            if peak < rated or peak > self.spec.mass_model["overload_ratio_max"] * rated * (1 + 1e-9):
                return False, "motor peak/rated ratio"
            if self.options.motor_thermal == "winding":
                veh = self.vehicle(z)
                lasts = thermal.peak_duration(veh, level=thermal.FULL_PEAK)
                if lasts < self.spec.mass_model["peak_duration_s"] * (1 - 1e-9):
                    return False, f"motor peak lasts {lasts:.3g} s"
        if self.two_motors:
            values, lows, _, owners = self.propeller_motor_rows(ca.DM(np.asarray(z, float)))
            for value, low, owner in zip(values, lows, owners, strict=True):
                if float(value) < low - 1e-9:
                    return False, owner
        for k, req in enumerate(transient):
            try:
                self._solver(req).check_geometry(self.vehicle(z, req), req.problem)
                try:
                    r = self.resolve(req, z)
                except (InfeasibleError, SolverError):
                    if guesses is None:
                        raise
                    r = self.resolve(req, z, guesses[k])
            except (InfeasibleError, SolverError, InputError) as exc:
                return False, f"{req.name}: {exc}"
            if r.final_time_s > self.limit(req) * (1.0 + 1e-6):
                return False, f"{req.name} ({r.final_time_s:.4g} s)"
        return True, ""

    def grid_check(self, z: np.ndarray, objective: float, transient: list[Requirement],
                   guesses: list[Solution] | None = None) -> dict[str, Any]:
        """A coarse grid over the spec's two design variables (the others at the sized values): the best
        feasible grid design, by the ordinary solves and simulation, evaluated in order of objective."""
        grid = self.spec.grid
        idx = [self.names.index(g) for g in grid]
        n = self.spec.grid_points
        axes = [np.linspace(self.design.lower[i], self.design.upper[i], n) for i in idx]
        # the peak power costs no mass: with the rating on the grid, it takes its largest allowed value
        tie_peak = "rated_power_kw" in grid and "peak_power_kw" in self.names and "peak_power_kw" not in grid
        ratio = self.spec.mass_model["overload_ratio_max"]
        if self.options.motor_thermal == "winding":
            ratio = min(ratio, thermal.peak_ratio_for(self.spec.mass_model["peak_duration_s"], self.base))
        cands = []
        for point in itertools.product(*axes):
            zz = np.array(z, float).copy()
            zz[idx] = point
            if tie_peak:
                k = self.names.index("peak_power_kw")
                rated = zz[self.names.index("rated_power_kw")]
                zz[k] = min(self.design.upper[k], ratio * rated * (1.0 - 1e-9))
            f = self.objective_value(zz, np.zeros(len(transient)), transient)
            cands.append((f, zz))
        cands.sort(key=lambda c: c[0])
        evaluated, best, best_z, reasons = 0, math.inf, None, {}
        for f, zz in cands:
            f_true = f
            evaluated += 1
            ok, why = self.feasible(zz, transient, guesses)
            if ok:
                if self.spec.objective == "weighted":
                    k = [r.name for r in transient].index(self.spec.weighted_requirement)
                    f_true = f + self.spec.time_weight_kg_per_s * self.resolve(transient[k], zz).final_time_s
                best, best_z = f_true, zz
                if self.spec.objective != "weighted":
                    break
            else:
                reasons[why.split(" ")[0].rstrip(":")] = reasons.get(why.split(" ")[0].rstrip(":"), 0) + 1
            if self.spec.objective == "weighted" and evaluated >= 12:
                break
        return {"variables": list(grid), "points": n, "evaluated": evaluated, "of": len(cands),
                "best_objective": best, "best_design": dict(zip(self.names, map(float, best_z), strict=True))
                if best_z is not None else None, "sized_objective": objective,
                "sized_no_worse": bool(objective <= best + 1e-6 * max(abs(best), 1.0)) if math.isfinite(best)
                else True, "infeasible_by": reasons}

    # --- failure as information -------------------------------------------------------------------
    def diagnose(self, transient: list[Requirement], results: list[SolveResult], z0: np.ndarray) -> str:
        """Relax each requirement in turn: those whose removal makes the sizing feasible conflict with the
        rest. Returns a one-paragraph diagnosis."""
        fixes = []
        for req in self.spec.requirements:
            if req.kind == "transient":
                keep = [r for r in transient if r.name != req.name]
                keep_res = [s for r, s in zip(transient, results, strict=True) if r.name != req.name]
                nlp, _ = self.build(keep, keep_res)
                res = self.solve_design(nlp, keep, z0, keep_res)
            else:
                nlp, _ = self.build(transient, results, relaxed=(req.name,))
                res = self.solve_design(nlp, transient, z0, results)
            if res.success:
                fixes.append(f"without '{req.name}' the best design ({self.spec.objective} {res.objective:.4g}) "
                             + self._shortfall(req, res.design))
        if not fixes:
            return ("infeasible: no single requirement's removal makes the sizing feasible; the bounds of the "
                    "design cannot meet several requirements together")
        names = [f.split("'")[1] for f in fixes]
        return (f"infeasible: {' and '.join(repr(n) for n in names)} conflict within the design bounds: "
                + "; ".join(fixes))

    def _shortfall(self, req: Requirement, z: np.ndarray) -> str:
        """What a requirement's value is at a design (that was sized without it), against its limit."""
        bounds = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.names, z, strict=True)
                           if math.isclose(v, self.design.upper[self.names.index(n)], rel_tol=1e-6)
                           or math.isclose(v, self.design.lower[self.names.index(n)], rel_tol=1e-6))
        at = f" ({bounds} at {'its bound' if bounds.count('=') == 1 else 'their bounds'})" if bounds else ""
        if req.kind == "transient":
            try:
                value = f"takes {self.resolve(req, z).final_time_s:.4g} s"
            except (InfeasibleError, SolverError) as exc:
                value = f"fails it ({str(exc).removeprefix('infeasible: ')})"
            return f"{value}{at}; needed within {self.limit(req):g} s"
        value, limit, unit, sense = self.steady_value(z, req)
        word = "reaches" if sense == "min" else "takes"
        return f"{word} {value:.4g} {unit}{at}; needed {'>=' if sense == 'min' else '<='} {limit:g} {unit}"

    # --- the Pareto front ---------------------------------------------------------------------------
    def pareto(self, points: int, nlp: CoDesignNLP, transient: list[Requirement], results: list[SolveResult],
               best: CoDesignResult, owners: list[str]) -> list[dict[str, Any]]:
        """The motor mass against the pareto requirement's time by epsilon-constraint: from the sized design's
        time down to the fastest the bounds allow, each point warm-started from its neighbour."""
        name = self.spec.pareto_requirement
        k = [r.name for r in transient].index(name)
        t_slow = float(best.metrics[k])
        # the fastest end: minimise the time alone (a second NLP with that objective)
        saved = self.spec
        self.spec = dataclasses.replace(saved, objective="weighted", time_weight_kg_per_s=1e4,
                                        weighted_requirement=name)
        try:
            fast_nlp, _ = self.build(transient, results)
            fast = self.solve_design(fast_nlp, transient, best.design, results)
        finally:
            self.spec = saved
        t_fast = float(fast.metrics[k]) if fast.success else t_slow
        front = [{"time_s": t_slow, "motor_mass_kg": float(self.motor_mass(best.design)), "status": best.status,
                  "design": dict(zip(self.names, map(float, best.design), strict=True)), "epsilon_s": math.inf}]
        row = owners.index(name)
        prev = best
        prev_solutions = [dataclasses.replace(r, solution=sol) for r, sol in zip(results, best.solutions, strict=True)]
        for eps_t in np.linspace(t_slow, t_fast, points)[1:-1]:
            # each point from its neighbour: its design and trajectories as the (primal) start
            r = self.solve_design(nlp, transient, prev.design, prev_solutions, upper_override={row: float(eps_t)})
            front.append({"time_s": float(r.metrics[k]), "motor_mass_kg": float(self.motor_mass(r.design)),
                          "status": r.status, "design": dict(zip(self.names, map(float, r.design), strict=True)),
                          "epsilon_s": float(eps_t)})
            if r.success:
                prev = r
                prev_solutions = [dataclasses.replace(s, solution=sol) for s, sol in zip(results, r.solutions,
                                                                                         strict=True)]
        # the fast end: the least mass within 0.1 % of the way above the fastest time, from the fastest design (its
        # own mass is only a tie-break of the time there: 47 kg where 35 kg was as fast); the fastest design itself
        # where that fails (an epsilon at its very time sits on the edge of feasibility)
        eps_t = t_fast + 1e-3 * (t_slow - t_fast)
        fast_solutions = [dataclasses.replace(s, solution=sol) for s, sol in zip(results, fast.solutions, strict=True)]
        end = self.solve_design(nlp, transient, fast.design, fast_solutions, upper_override={row: eps_t}) if (
            fast.success) else fast
        if not end.success:
            end, eps_t = fast, t_fast
        front.append({"time_s": float(end.metrics[k]), "motor_mass_kg": float(self.motor_mass(end.design)),
                      "status": end.status, "design": dict(zip(self.names, map(float, end.design), strict=True)),
                      "epsilon_s": eps_t})
        return front


def size(spec: SizingSpec, model: str | None = None, pareto: int = 0, grid: bool = True,
         progress: Any = None) -> SizingResult:
    """Size a :class:`~hepsopt.sizing_spec.SizingSpec` (see :class:`Sizer`)."""
    return Sizer(spec, model).run(pareto=pareto, grid=grid, progress=progress)


def design_vehicle_toml(result: SizingResult, spec: SizingSpec) -> str:
    """The sized design as a vehicle TOML (the fields it changes against the packaged vehicle)."""
    assert result.vehicle is not None
    from .vehicle import SECTIONS, load_vehicle

    packaged = load_vehicle()
    lines = [f"# sized by `hepsopt size {spec.name}`: {spec.objective} = {result.objective:.6g}",
             f"# motor mass {result.motor_mass_kg:.3f} kg (mass model of the sizing file); the gross and curb "
             "masses follow it"]
    if spec.two_speed:
        lines.append(f"# two-speed reduction: wheel_gear_ratio is the road (high) gear; the low gear is "
                     f"{result.design[LOW_GEAR]!r} (use it with --set wheel_gear_ratio=... on the slipway)")
    for section in SECTIONS:
        rows = [f"{f.name} = {float(getattr(result.vehicle, f.name))!r}  # {f.unit}" for f in FIELDS.values()
                if f.section == section and getattr(result.vehicle, f.name) != getattr(packaged, f.name)]
        if rows:
            lines += ["", f"[{section}]", *rows]
    return "\n".join(lines) + "\n"
