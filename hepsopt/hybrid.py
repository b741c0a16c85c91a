"""The series-hybrid powertrain over a mission: speed cycles on land, water crossings, egresses, idling.

A quasi-static (backward-facing, as FASTSim) simulation at the cycle's 1 s steps. At each step the
driver asks for the trace's next speed; the vehicle reaches it when the wheel force it needs is within
the motor envelope (torque, peak power), the tyre adhesion and what the battery and the generator can
give, else it accelerates as hard as they allow and the trace miss (time below the trace, distance
short) is recorded; a crossing sails slower for the same reason. The road loads come from
:func:`hepsopt.phases.land_forces` and the hull's resistance from :func:`hepsopt.phases.water_forces` (one
physics path with the egress); the shaft power follows with the driveline efficiency, the electrical power
with the motor-inverter losses (:mod:`hepsopt.physics.motor`: the loss map or the constant
``motor_efficiency``, model option ``motor_losses``; regeneration on land within the motor envelope and the
battery's charge limit, the rest to the friction brakes). An egress segment runs an egress problem
(:meth:`Powertrain.egress`). The energy management sets the generator's power each step: the thermostat and
the follower here (:data:`RULES`), the optimal EMS's schedule from :mod:`hepsopt.ems`; the battery
(:mod:`hepsopt.physics.battery`) and the engine-generator (:mod:`hepsopt.physics.generator`) close the
balance:

    fuel x generator efficiency + battery chemical energy drawn
        = kinetic energy gained + rolling + aerodynamic + grade + hull resistance (+ an egress's shaft energy)
          + propeller losses + friction brakes + driveline losses + motor losses + battery losses.

Not modelled: the winding temperature over a mission, a shift between gears.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from . import phases
from .errors import InfeasibleError, InputError
from .physics import battery, generator, motor, powertrain, propeller
from .physics.model_vehicle import effective_vehicle
from .physics.options import ModelOptions
from .physics.powertrain import envelope_wheel_force
from .vehicle import Vehicle

EMS = ("thermostat", "follower", "optimal")
#: what a :class:`Powertrain` steps itself: the two rules, and a given generator schedule (the optimal EMS's)
RULES = ("thermostat", "follower", "schedule")
#: the cycles shipped with hepsopt (``hepsopt/data/cycles``, from FASTSim 2.1.5: see its README there)
CYCLES = ("wltc_low_3", "wltc_medium_3a", "wmtc_part1", "udds", "hwfet")


def load_cycle(name_or_path: str) -> tuple[np.ndarray, np.ndarray]:
    """A speed cycle (time s, speed m/s) by shipped name or from a CSV of two columns, time (s) and speed
    (m/s), with a header row (FASTSim's ``cycSecs,cycMps,...`` or any two named columns)."""
    if name_or_path in CYCLES:
        path = Path(str(resources.files("hepsopt") / "data" / "cycles" / f"{name_or_path}.csv"))
    else:
        path = Path(name_or_path)
        if not path.is_file():
            raise InputError(f"cycle '{name_or_path}': not a shipped cycle ({', '.join(CYCLES)}) nor a CSV file")
    try:
        with path.open(encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except UnicodeDecodeError:
        raise InputError(f"cycle {path}: not UTF-8 text (a CSV of time (s), speed (m/s))") from None
    except OSError as exc:
        raise InputError(f"cycle {path}: cannot read ({exc.strerror or exc})") from None
    try:
        data = np.array([[float(r[0]), float(r[1])] for r in rows[1:] if r], float).reshape(-1, 2)
    except (ValueError, IndexError):
        raise InputError(f"cycle {path}: expected a header row and rows of time (s), speed (m/s)") from None
    if data.shape[0] < 2:
        raise InputError(f"cycle {path}: {data.shape[0]} row(s) of time (s), speed (m/s) after the header: "
                         "allowed at least 2")
    t, v = data[:, 0], data[:, 1]
    if t.size < 2 or np.any(np.diff(t) <= 0) or np.any(v < 0) or not np.all(np.isfinite(data)):
        raise InputError(f"cycle {path}: the times must increase and the speeds be finite and >= 0 m/s")
    return t, v


@dataclass
class Ledger:
    """Energies of a mission (J), summed step by step; ``series`` keeps the per-step time history."""

    fuel_J: float = 0.0  # noqa: N815
    fuel_kg: float = 0.0
    generator_J: float = 0.0  # noqa: N815
    battery_chemical_J: float = 0.0  # noqa: N815
    battery_loss_J: float = 0.0  # noqa: N815
    motor_loss_J: float = 0.0  # noqa: N815
    driveline_loss_J: float = 0.0  # noqa: N815
    rolling_J: float = 0.0  # noqa: N815
    aero_J: float = 0.0  # noqa: N815
    grade_J: float = 0.0  # noqa: N815
    hull_J: float = 0.0  # noqa: N815
    propeller_loss_J: float = 0.0  # noqa: N815
    brakes_J: float = 0.0  # noqa: N815
    kinetic_J: float = 0.0  # noqa: N815
    egress_shaft_J: float = 0.0  # noqa: N815  (an egress segment's shaft energy: its motion and loads, lumped)
    engine_on_s: float = 0.0
    engine_starts: int = 0
    time_short_s: float = 0.0
    distance_short_m: float = 0.0
    distance_m: float = 0.0
    series: dict[str, list[float]] = field(default_factory=dict)

    def record(self, **values: float) -> None:
        """Append one step's values to the time history."""
        for k, v in values.items():
            self.series.setdefault(k, []).append(float(v))

    @property
    def losses_J(self) -> dict[str, float]:  # noqa: N802
        """Every loss by component (J): generator, battery, motor-inverter, driveline, propeller, brakes."""
        return {"generator": self.fuel_J - self.generator_J, "battery": self.battery_loss_J,
                "motor_inverter": self.motor_loss_J, "driveline": self.driveline_loss_J,
                "propeller": self.propeller_loss_J, "brakes": self.brakes_J}

    @property
    def traction_J(self) -> float:  # noqa: N802
        """What the motion took (J): kinetic energy gained and every road and hull load (an egress segment's
        as its shaft energy, with its propeller and driveline losses inside)."""
        return self.kinetic_J + self.rolling_J + self.aero_J + self.grade_J + self.hull_J + self.egress_shaft_J

    def balance_rel_error(self) -> float:
        """|supplied - used| / the total: fuel x efficiency + battery drawn against traction + losses."""
        supplied = self.generator_J + self.battery_chemical_J
        used = (self.traction_J + self.battery_loss_J + self.motor_loss_J + self.driveline_loss_J
                + self.propeller_loss_J + self.brakes_J)
        scale = max(abs(self.generator_J) + abs(self.battery_chemical_J), 1.0)
        return abs(supplied - used) / scale


class Powertrain:
    """The vehicle's series-hybrid powertrain stepping through a mission under an EMS."""

    def __init__(self, vehicle: Vehicle, options: ModelOptions, ems: str = "thermostat",
                 schedule: np.ndarray | None = None, soc_window: bool = True, demand_only: bool = False):
        """``ems`` one of :data:`RULES`; ``schedule``: the generator's electrical power (W) for each step, for
        ``schedule`` (None: 0); ``soc_window=False`` keeps the battery's power limits at every SOC (the
        optimal EMS keeps the window as bounds of its own). With the window the battery never gives or takes
        more than takes its SOC to ``soc_min`` or ``soc_max`` in a step (a BMS's limit): the motor then has
        less, and the trace miss records it.

        ``demand_only``: the motor's electrical demand of a mission, for the optimal EMS and the energy
        sizing, which choose the generator and keep the SOC window themselves: the supply is whatever any
        schedule could give (the battery's discharge limit plus the generator's rating, regeneration up to
        the battery's charge limit) and no battery or generator is stepped (the SOC stays where it starts,
        no fuel is burnt)."""
        if ems not in RULES:
            raise InputError(f"--ems {ems}: allowed {', '.join(EMS)}")
        self.veh, self.options, self.ems = effective_vehicle(vehicle, options), options, ems
        self.schedule = None if schedule is None else np.asarray(schedule, float)
        self.soc_window = soc_window and not demand_only
        self.demand_only = demand_only
        self.step = 0
        self.optimal: Any = None  # the optimal EMS's solution when this is its replay (hepsopt.ems.OptimalEMS)
        self.soc = float(vehicle.soc_initial)
        self.engine_on = False
        self.on_since = 0.0
        self.t = 0.0
        self.v = 0.0
        self.ledger = Ledger()

    # --- the energy management ----------------------------------------------------------------------
    def generator_power(self, demand_W: float) -> float:  # noqa: N803
        """The generator's electrical power (W) this step, for a battery-side demand (W).

        ``thermostat`` (the paper's): on at ``thermostat_soc_low``, off at ``thermostat_soc_high`` (after its
        least on-time), at its best-BSFC power while on. ``follower`` (a load follower): switched by the
        same thresholds, it supplies the demand plus a tenth of its rating to charge, within 20 % of its
        rating and the rating."""
        veh = self.veh
        was_on = self.engine_on
        if self.ems == "schedule":
            power = 0.0 if self.schedule is None else float(self.schedule[self.step])
            self.engine_on = power > 0.0
            if self.engine_on and not was_on:
                self.ledger.engine_starts += 1
            return power
        if not self.engine_on and self.soc <= veh.thermostat_soc_low:
            self.engine_on = True
        elif (self.engine_on and self.soc >= veh.thermostat_soc_high
              and self.t - self.on_since >= veh.generator_min_on_s):
            self.engine_on = False
        if not self.engine_on:
            power = 0.0
        elif self.ems == "thermostat":
            power = generator.best_power_W(veh)
        else:
            rated = veh.generator_power_kw * 1e3
            power = min(max(demand_W + 0.1 * rated, generator.LOAD_RANGE[0] * rated), rated)
        if self.engine_on and not was_on:
            self.on_since = self.t
            self.ledger.engine_starts += 1
        return power

    def running_output_W(self) -> float:  # noqa: N802
        """What the generator gives while braking if it is running (W): the thermostat's best point, the
        follower's least load; 0 when off."""
        if not self.engine_on or self.ems == "schedule":  # a schedule's generator gives way to regeneration
            return 0.0
        if self.ems == "thermostat":
            return generator.best_power_W(self.veh)
        return generator.LOAD_RANGE[0] * self.veh.generator_power_kw * 1e3

    def charge_limit_W(self, dt: float | None = None) -> float:  # noqa: N802
        """The terminal power the battery may take (W) in a step of ``dt`` s: its charge limit, and with the
        SOC window no more than brings its SOC to ``soc_max`` in the step (none at the top)."""
        limit = self.veh.battery_charge_power_kw * 1e3
        if not self.soc_window:
            return limit
        if self.soc >= self.veh.soc_max:
            return 0.0
        return min(limit, -self._power_for_current(-(self.veh.soc_max - self.soc), dt))

    def discharge_limit_W(self, dt: float | None = None) -> float:  # noqa: N802
        """The terminal power the battery may give (W) in a step of ``dt`` s: its discharge limit, and with
        the SOC window no more than brings its SOC to ``soc_min`` in the step (none at the bottom)."""
        limit = self.veh.battery_discharge_power_kw * 1e3
        if not self.soc_window:
            return limit
        if self.soc <= self.veh.soc_min:
            return 0.0
        return min(limit, self._power_for_current(self.soc - self.veh.soc_min, dt))

    def _power_for_current(self, soc_change: float, dt: float | None) -> float:
        """The terminal power (W) whose current moves the SOC by ``soc_change`` (> 0 discharging) in a step
        of ``dt`` s (:func:`hepsopt.physics.battery.step`'s first-order step: ``I = dSOC Q / dt``, the
        terminal power ``V_oc I - R I^2``, at most the pack's largest ``V_oc^2 / (4 R)``); inf without a
        step length."""
        if dt is None or dt <= 0.0:
            return math.inf
        ocv = float(battery.open_circuit_voltage(self.soc, self.veh))
        r = float(self.veh.battery_resistance_ohm)
        i = soc_change * float(battery.charge_capacity_C(self.veh)) / dt
        i = min(i, 0.5 * ocv / r)  # the largest power: beyond it a larger current gives less
        return ocv * i - r * i * i

    # --- one step -----------------------------------------------------------------------------------
    def _battery(self, battery_power_W: float, dt: float) -> None:  # noqa: N803
        self.soc, chem, loss = battery.step(battery_power_W, self.soc, dt, self.veh)
        if self.soc_window:  # a step at the energy limit lands on the bound up to rounding (1e-12): on it
            lo, hi = self.veh.soc_min, self.veh.soc_max
            if lo - 1e-9 < self.soc < lo:
                self.soc = lo
            elif hi < self.soc < hi + 1e-9:
                self.soc = hi
        self.ledger.battery_chemical_J += chem
        self.ledger.battery_loss_J += loss

    def _electrical(self, motor_electric_W: float, dt: float) -> None:  # noqa: N803
        """Share a motor's electrical power between the generator and the battery for one step."""
        veh = self.veh
        if self.demand_only:
            self.step += 1
            self.ledger.record(t=self.t, soc=self.soc, P_generator=0.0, P_battery=motor_electric_W,
                               P_motor=motor_electric_W, engine_on=0.0)
            return
        p_gen = self.generator_power(motor_electric_W)
        charge_max = self.charge_limit_W(dt)
        on_share = float(self.engine_on)
        if self.ems == "schedule":  # time-shared at the best point below it: fuel on the BSFC's convex hull
            fuel = generator.shared_fuel_rate_kg_s(p_gen, veh) * dt
            on_share = min(p_gen / generator.best_power_W(veh), 1.0)
            self.ledger.engine_on_s += dt * on_share
        else:
            if p_gen > 0.0 and motor_electric_W - p_gen < -charge_max:
                # the battery cannot take it all: the generator gives less, but never below its least load
                # (the braking has left room for that, see land_step)
                p_gen = max(motor_electric_W + charge_max, generator.LOAD_RANGE[0] * veh.generator_power_kw * 1e3)
                if self.soc_window and motor_electric_W - p_gen < -charge_max:
                    # at the top of the window even its least load is too much: the BMS turns it down
                    p_gen = max(motor_electric_W + charge_max, 0.0)
            fuel = generator.fuel_rate_kg_s(p_gen, veh) * dt
            if self.engine_on:
                self.ledger.engine_on_s += dt
        self.ledger.fuel_kg += fuel
        self.ledger.fuel_J += fuel * veh.fuel_lhv_mj_kg * 1e6
        self.ledger.generator_J += p_gen * dt
        self.step += 1
        self._battery(motor_electric_W - p_gen, dt)
        self.ledger.record(t=self.t, soc=self.soc, P_generator=p_gen, P_battery=motor_electric_W - p_gen,
                           P_motor=motor_electric_W, engine_on=on_share)

    def land_step(self, v_target: float, dt: float, grade_rad: float = 0.0) -> None:
        """Drive one step on land toward the speed ``v_target`` (m/s)."""
        veh, opts = self.veh, self.options
        eta_d = veh.driveline_efficiency
        m_eff = veh.rotating_mass_factor * veh.mass_kg

        def wheel_force(v1: float) -> tuple[float, dict[str, Any]]:
            v_avg = 0.5 * (self.v + v1)
            f = phases.land_forces(v_avg, 0.0, veh, grade_rad, opts)
            return m_eff * (v1 - self.v) / dt + float(f["F_f"] + f["F_w"] + f["F_i"]), f

        def available(v1: float) -> float:
            """The wheel force the motor, the tyres and the battery allow at the step's mean speed."""
            v_avg = max(0.5 * (self.v + v1), 1e-3)
            force = float(envelope_wheel_force(v_avg, veh, veh.peak_power_W))
            if opts.traction_limit == "on":
                force = min(force, float(phases.land_envelope(v_avg, veh, grade_rad, opts)))
            omega = float(powertrain.wheel_motor_speed(v_avg, veh.wheel_gear_ratio, veh.wheel_radius_m))
            shaft = motor.shaft_power_W(self._supply_W(dt), omega, veh, opts.motor_losses)
            return min(force, max(shaft, 0.0) * eta_d / v_avg)

        v1 = v_target
        force, f = wheel_force(v1)
        if force > available(v1):  # as hard as it can: the largest v1 whose need equals what is available
            lo, hi = 0.0, v_target
            if wheel_force(lo)[0] > available(lo):
                v1 = 0.0
            else:
                v1 = brentq(lambda x: wheel_force(x)[0] - available(x), lo, hi, xtol=1e-10)
            force, f = wheel_force(v1)
        v_avg = 0.5 * (self.v + v1)
        p_wheel = force * v_avg
        lg = self.ledger
        lg.rolling_J += float(f["F_f"]) * v_avg * dt
        lg.aero_J += float(f["F_w"]) * v_avg * dt
        lg.grade_J += float(f["F_i"]) * v_avg * dt
        lg.kinetic_J += 0.5 * m_eff * (v1 * v1 - self.v * self.v)
        omega = float(powertrain.wheel_motor_speed(v_avg, veh.wheel_gear_ratio, veh.wheel_radius_m))
        if p_wheel >= 0.0:
            p_shaft = p_wheel / eta_d
            p_el = float(motor.electrical_power_W(p_shaft, omega, veh, opts.motor_losses))
        else:  # braking: regenerate what the motor envelope and the battery's charge limit take, brake the rest
            regen_wheel = max(p_wheel, -float(envelope_wheel_force(max(v_avg, 1e-3), veh, veh.peak_power_W)) * v_avg)
            room = max(self.charge_limit_W(dt) - self.running_output_W(), 0.0)  # the generator's output goes in too
            regen_wheel = max(regen_wheel, motor.shaft_power_W(-room, omega, veh, opts.motor_losses) / eta_d)
            p_shaft = regen_wheel * eta_d
            p_el = float(motor.electrical_power_W(p_shaft, omega, veh, opts.motor_losses))
            if p_el > 0.0:  # so little to recover that the drive's losses exceed it: the brakes take it all
                regen_wheel = p_shaft = p_el = 0.0
            lg.brakes_J += (regen_wheel - p_wheel) * dt
            p_wheel = regen_wheel
        lg.driveline_loss_J += abs(p_shaft - p_wheel) * dt
        lg.motor_loss_J += (p_el - p_shaft) * dt
        short = v_target - v1
        if short > 1e-9:
            lg.time_short_s += dt
        lg.distance_short_m += max(short, 0.0) * dt
        lg.distance_m += v_avg * dt
        self._electrical(p_el, dt)
        self.v = v1
        self.t += dt
        self.ledger.record(v=v1, v_target=v_target)

    def _water_power(self, speed: float) -> tuple[float, float, float, float]:
        """At a constant speed (m/s) in calm water: (hull resistance N, shaft power W, propeller power W,
        electrical power W): the propeller speed whose net thrust is the resistance, its torque."""
        veh, opts = self.veh, self.options
        r_t = float(phases.water_forces(speed, 0.0, veh, opts)["R_T"])
        share = float(phases.water_immersion(veh, opts))
        n = brentq(lambda x: share * float(propeller.open_water_thrust(x, speed, veh)) - r_t, 1e-6, 1e3, xtol=1e-12)
        gw = veh.propeller_gear_ratio
        torque = float(propeller.torque_from_speed(n, speed, veh)) / (veh.driveline_efficiency * gw)
        p_shaft = torque * 2.0 * math.pi * gw * n
        machine = powertrain.propeller_motor(veh) if opts.drivetrain == "two_motors" else veh  # the one that drives it
        if p_shaft > machine.peak_power_W * (1 + 1e-9) or torque > machine.max_torque_nm * (1 + 1e-9):
            which = "the propeller motor" if machine is not veh else "the motor"
            raise InfeasibleError(f"infeasible: water speed {3.6 * speed:g} km/h needs {p_shaft / 1e3:.2f} kW and "
                                  f"{torque:.1f} N*m: beyond {which} ({machine.peak_power_kw:g} kW, "
                                  f"{machine.max_torque_nm:g} N*m)")
        p_el = float(motor.electrical_power_W(p_shaft, 2.0 * math.pi * gw * n, machine, opts.motor_losses))
        return r_t, p_shaft, p_shaft * veh.driveline_efficiency, p_el

    def _supply_W(self, dt: float | None = None) -> float:  # noqa: N802
        """What the battery and the generator can give in a step of ``dt`` s (W), the generator as the EMS
        will run it (for ``demand_only``: at its rating)."""
        veh = self.veh
        if self.demand_only:
            gen = veh.generator_power_kw * 1e3
        elif self.ems == "schedule":
            gen = 0.0 if self.schedule is None else float(self.schedule[self.step])
        elif self.engine_on or self.soc <= veh.thermostat_soc_low:
            gen = generator.best_power_W(veh) if self.ems == "thermostat" else veh.generator_power_kw * 1e3
        else:
            gen = 0.0
        return self.discharge_limit_W(dt) + gen

    def water_step(self, speed: float, dt: float) -> float:
        """Cruise one step in calm water at a constant speed (m/s), or slower where the battery and the
        generator cannot give its power (an empty battery, the engine off): the trace miss records it.
        Returns the speed sailed (m/s)."""
        r_t, p_shaft, p_prop, p_el = self._water_power(speed)
        supply = self._supply_W(dt)
        sailed = speed
        if p_el > supply * (1 + 1e-12):  # as fast as the supply allows (at rest if not even that)
            low = 0.05 * speed
            if self._water_power(low)[3] > supply:
                sailed = 0.0
            else:
                sailed = brentq(lambda x: self._water_power(x)[3] - supply, low, speed, xtol=1e-10)
            self.ledger.time_short_s += dt
            self.ledger.distance_short_m += (speed - sailed) * dt
            r_t, p_shaft, p_prop, p_el = self._water_power(sailed) if sailed > 0.0 else (0.0, 0.0, 0.0, 0.0)
        lg = self.ledger
        lg.hull_J += r_t * sailed * dt
        lg.propeller_loss_J += (p_prop - r_t * sailed) * dt
        lg.driveline_loss_J += (p_shaft - p_prop) * dt
        lg.motor_loss_J += (p_el - p_shaft) * dt
        lg.distance_m += sailed * dt
        self._electrical(p_el, dt)
        self.t += dt
        self.ledger.record(v=sailed, v_target=speed)
        return sailed

    def idle_step(self, dt: float) -> None:
        """Stand still for a step (the generator may run and charge); a vehicle still moving (after an egress)
        brakes to rest in this step first."""
        if self.v > 0.0:
            self.land_step(0.0, dt)
            return
        self._electrical(0.0, dt)
        self.t += dt
        self.ledger.record(v=0.0, v_target=0.0)

    # --- segments -----------------------------------------------------------------------------------
    def drive_cycle(self, t: np.ndarray, v: np.ndarray) -> None:
        """Follow a speed trace (s, m/s) on a level road."""
        for i in range(1, t.size):
            self.land_step(float(v[i]), float(t[i] - t[i - 1]))

    def egress_generator_W(self) -> float:  # noqa: N802
        """The generator's output (W) an egress OCP with ``egress_battery = rint`` takes as constant: what the EMS
        gives as the segment starts (the thermostat's best point or the follower's rating, the egress's demand
        being above it, while running; a schedule's step; 0 when off or for the demand pass)."""
        if self.demand_only or (not self.engine_on and self.ems != "schedule"):
            return 0.0
        if self.ems == "schedule":
            return 0.0 if self.schedule is None else float(self.schedule[min(self.step, self.schedule.size - 1)])
        if self.ems == "thermostat":
            return generator.best_power_W(self.veh)
        return self.veh.generator_power_kw * 1e3

    def egress(self, problem_name: str, law: str = "envelope") -> float:
        """Climb out of the water as an egress problem (``problem_name``: its slipway, distances and start) with
        this vehicle: by the full-envelope law (the paper's policy) or the time-optimal solution (``optimal``,
        an IPOPT solve). Steps the battery and generator through the run's samples with the egress phases'
        electrical power (through the same loss model as the rest of the mission, ``motor_losses``), the shaft's
        share of it from the run's shaft power; the vehicle leaves at the run's final speed.
        Returns the egress time (s); an egress the vehicle cannot climb is an :class:`InputError`."""
        from .egress import EgressSolver, parameter_vector
        from .problems import load_problem

        problem = load_problem(problem_name)
        veh = self.veh.replace(**problem.vehicle_overrides) if problem.vehicle_overrides else self.veh
        if self.options.egress_battery == "rint":
            # the OCP's pack starts where the mission's is, under the generator's output as the segment starts
            veh = veh.replace(soc_initial=self.soc)
            problem = problem.with_values({"egress_battery": "rint",
                                           "generator_output_kw": self.egress_generator_W() / 1e3})
        solver = EgressSolver(problem, self.options)
        if law == "optimal":
            res = solver.solve(veh, problem)  # an infeasible or failed climb raises (exit 3, 4)
            if res.solution is None or res.status != "optimal":
                raise InputError(f"egress segment {problem.name}: the optimal climb failed ({res.status})")
            outs = res.outputs
            t = np.concatenate([o["t"] for o in outs])
            e = np.concatenate([o["E_batt"] for o in outs])
            v = np.concatenate([o["v"] for o in outs])
            shaft = np.concatenate([o["P_shaft"] for o in outs])
        else:
            run = solver.envelope(parameter_vector(veh, problem))
            if run.stalled:
                raise InputError(f"egress segment {problem.name}: the vehicle cannot climb it: {run.diagnosis}")
            t = np.concatenate([tr.t for tr in run.trajectories])
            e = np.concatenate([tr.states["E_batt"] for tr in run.trajectories])
            v = np.concatenate([tr.v for tr in run.trajectories])
            shaft = np.concatenate([tr.outputs["P_shaft"] for tr in run.trajectories])
        keep = np.concatenate([[True], np.diff(t) > 1e-9])
        t, e, v, shaft = t[keep], e[keep], v[keep], shaft[keep]
        w_shaft = np.concatenate([[0.0], np.cumsum(0.5 * (shaft[1:] + shaft[:-1]) * np.diff(t))])  # J
        # steps of about EGRESS_STEP_S: the energy at the grid's times is the run's, so each step's mean power
        # is exact (the run's adaptive samples go down to 1e-5 s)
        grid = np.linspace(t[0], t[-1], max(int(np.ceil((t[-1] - t[0]) / EGRESS_STEP_S)), 1) + 1)
        t, e, v, w_shaft = grid, np.interp(grid, t, e), np.interp(grid, t, v), np.interp(grid, t, w_shaft)
        t_start = self.t
        for i in range(t.size - 1):
            dt = float(t[i + 1] - t[i])
            p_el = float(e[i + 1] - e[i]) / dt
            supply = self._supply_W(dt)
            if self.soc_window and p_el > supply * (1 + 1e-9) + 1e-6:
                raise InfeasibleError(
                    f"egress segment {problem.name}: at t = {t[i] - t[0]:.2f} s of the climb the motor needs "
                    f"{p_el / 1e3:.2f} kW but the battery (SOC {self.soc:.3f}, discharge limit "
                    f"{veh.battery_discharge_power_kw:g} kW) and the generator give {supply / 1e3:.2f} kW")
            shaft_J = float(w_shaft[i + 1] - w_shaft[i])
            self.ledger.egress_shaft_J += shaft_J
            self.ledger.motor_loss_J += p_el * dt - shaft_J
            self._electrical(p_el, dt)
            self.t += dt
            self.ledger.record(v=float(v[i + 1]), v_target=float(v[i + 1]))
        self.ledger.distance_m += problem.si()["start_distance_m"] + problem.si()["end_distance_m"]
        self.v = float(v[-1])
        return self.t - t_start

    def cross_water(self, distance_m: float, speed: float, dt: float = 1.0) -> None:
        """A crossing of ``distance_m`` at a constant ``speed`` (m/s), slower where the supply cannot give it
        (:meth:`water_step`), in steps of ``dt`` (the last one shorter)."""
        remaining, idle, pace = distance_m, 0, speed
        while remaining > 1e-9:
            step = min(dt, remaining / pace)  # the last step at the pace sailed: no tail of ever shorter steps
            sailed = self.water_step(speed, step)
            remaining -= sailed * step
            pace = sailed if sailed > 0.0 else speed
            idle = idle + 1 if sailed == 0.0 else 0
            if idle > 3600:
                raise InputError(f"water crossing: stopped for an hour with {remaining:.0f} m to go: the battery is "
                                 "empty and the generator does not run (check the SOC window and the EMS thresholds)")


# --- missions --------------------------------------------------------------------------------------
SEGMENT_KEYS = {"cycle": ({"cycle"}, {"repeats"}), "water": ({"distance_km", "speed_kmh"}, set()),
                "idle": ({"duration_s"}, set()), "egress": ({"problem"}, {"law"})}
EGRESS_LAWS = ("envelope", "optimal")
#: the step (s) an egress segment's run is resampled to for the battery and the generator
EGRESS_STEP_S = 0.25


@dataclass(frozen=True)
class Mission:
    """A validated mission: segments in order, repeated."""

    name: str
    description: str
    source: str
    vehicle_path: str | None
    model: str
    ems: str
    repeats: int
    segments: tuple[dict[str, Any], ...]


def load_mission(name_or_path: str) -> Mission:
    """Load a mission TOML (``kind = "mission"``) by name or path; one-line errors naming the field."""
    from .physics.options import model_options
    from .problems import read_problem_file

    path, data, where = read_problem_file(name_or_path, "mission", {"kind", "name", "description", "vehicle",
                                                                     "model", "ems", "repeats", "segments"})
    model = str(data.get("model", "consistent"))
    model_options(model)
    ems = data.get("ems", "thermostat")
    if ems not in EMS:
        raise InputError(f"{where}: ems = {ems!r}: allowed {', '.join(EMS)}")
    repeats = data.get("repeats", 1)
    if isinstance(repeats, bool) or not isinstance(repeats, int) or not 1 <= repeats <= 1000:
        raise InputError(f"{where}: repeats = {repeats!r}: allowed an integer 1 to 1000")
    segs = data.get("segments", [])
    if not isinstance(segs, list) or not segs:
        raise InputError(f"{where}: [[segments]] must list at least one segment")
    out = []
    for i, seg in enumerate(segs):
        kind = seg.get("kind") if isinstance(seg, dict) else None
        if kind not in SEGMENT_KEYS:
            raise InputError(f"{where}: segment {i + 1}: kind = {kind!r}: allowed {', '.join(SEGMENT_KEYS)}")
        need, optional = SEGMENT_KEYS[kind]
        extra = set(seg) - need - optional - {"kind"}
        if extra or not need <= set(seg):
            raise InputError(f"{where}: segment {i + 1} ({kind}) needs {', '.join(sorted(need))}"
                             + (f" (optional: {', '.join(sorted(optional))})" if optional else "")
                             + (f"; unknown {', '.join(sorted(extra))}" if extra else ""))
        for key, lo, hi in (("distance_km", 0.001, 1000.0), ("speed_kmh", 0.1, 30.0), ("duration_s", 0.001, 1e6)):
            if key in seg and (isinstance(seg[key], bool) or not isinstance(seg[key], int | float)
                               or not lo <= seg[key] <= hi):
                raise InputError(f"{where}: segment {i + 1}: {key} = {seg[key]!r}: allowed {lo:g} to {hi:g}")
        if kind == "egress":
            from .problems import find_problem

            law = seg.get("law", "envelope")
            if law not in EGRESS_LAWS:
                raise InputError(f"{where}: segment {i + 1}: law = {law!r}: allowed {', '.join(EGRESS_LAWS)}")
            prob = str(seg["problem"])
            local = (path.parent / prob).resolve()
            seg = {**seg, "problem": str(local) if local.is_file() else prob}
            find_problem(seg["problem"], "egress")
        if kind == "cycle":
            cyc = str(seg["cycle"])
            if cyc not in CYCLES and not cyc.endswith(".csv"):
                raise InputError(f"{where}: segment {i + 1}: cycle = {cyc!r}: allowed {', '.join(CYCLES)} or a CSV")
            seg = {**seg, "cycle": cyc if cyc in CYCLES else str((path.parent / cyc).resolve())}
            load_cycle(seg["cycle"])
        out.append(dict(seg))
    vehicle = data.get("vehicle", "paper")
    return Mission(name=str(data.get("name", path.stem)), description=str(data.get("description", "")), source=where,
                   vehicle_path=None if vehicle == "paper" else str((path.parent / str(vehicle)).resolve()),
                   model=model, ems=str(ems), repeats=int(repeats), segments=tuple(out))


def run_mission(mission: Mission, vehicle: Vehicle, options: ModelOptions, ems: str | None = None,
                final_soc: float | None = None) -> Powertrain:
    """Simulate a mission; returns the powertrain (its ``ledger`` holds the energies and the time history).

    ``ems = "optimal"`` solves the optimal energy management (:func:`hepsopt.ems.optimal_mission`) to the
    ``final_soc`` (default: the initial) and returns the replay of its generator schedule (its ``optimal``
    attribute holds the solution)."""
    ems = ems or mission.ems
    if ems == "optimal":
        from .ems import optimal_mission

        return optimal_mission(mission, vehicle, options, final_soc)[0]
    if ems not in EMS:
        raise InputError(f"--ems {ems}: allowed {', '.join(EMS)}")
    return drive_mission(mission, Powertrain(vehicle, options, ems))


def drive_mission(mission: Mission, pt: Powertrain) -> Powertrain:
    """Step a powertrain through a mission's segments, repeats included; returns it."""
    for _ in range(mission.repeats):
        for seg in mission.segments:
            if seg["kind"] == "cycle":
                t, v = load_cycle(seg["cycle"])
                for _ in range(int(seg.get("repeats", 1))):
                    pt.drive_cycle(t, v)
            elif seg["kind"] == "egress":
                pt.egress(seg["problem"], seg.get("law", "envelope"))
            elif seg["kind"] == "water":
                pt.cross_water(float(seg["distance_km"]) * 1e3, float(seg["speed_kmh"]) / 3.6)
            else:
                remaining = float(seg["duration_s"])
                while remaining > 1e-9:
                    step = min(1.0, remaining)
                    pt.idle_step(step)
                    remaining -= step
    return pt


def mission_summary(pt: Powertrain) -> dict[str, Any]:
    """The numbers of ``mission.json``: energies (J), fuel, range, engine use, SOC, trace miss."""
    lg, veh = pt.ledger, pt.veh
    soc = np.asarray(lg.series.get("soc", [pt.soc]))
    e_cap = veh.battery_capacity_kwh * 3.6e6
    usable = (veh.soc_max - veh.soc_min) * e_cap
    tank = veh.fuel_tank_l * veh.fuel_density_kg_l * veh.fuel_lhv_mj_kg * 1e6 * generator.efficiency(
        generator.best_power_W(veh), veh)
    drawn = lg.generator_J + lg.battery_chemical_J
    per_m = drawn / lg.distance_m if lg.distance_m > 0 else math.inf
    return {"fuel_kg": lg.fuel_kg, "fuel_l": lg.fuel_kg / veh.fuel_density_kg_l, "fuel_J": lg.fuel_J,
            "generator_J": lg.generator_J, "battery_energy_J": lg.battery_chemical_J,
            "traction_energy_J": lg.traction_J, "losses_J": lg.losses_J,
            "energy_balance_rel_error": lg.balance_rel_error(), "distance_km": lg.distance_m / 1e3,
            "range_km": (usable + tank) / per_m / 1e3 if math.isfinite(per_m) and per_m > 0 else None,
            "range_battery_km": usable / per_m / 1e3 if math.isfinite(per_m) and per_m > 0 else None,
            "engine_on_s": lg.engine_on_s, "engine_starts": lg.engine_starts, "soc_min": float(soc.min()),
            "soc_max": float(soc.max()), "soc_final": pt.soc, "duration_s": pt.t,
            "trace_miss": {"time_s": lg.time_short_s, "distance_m": lg.distance_short_m}}
