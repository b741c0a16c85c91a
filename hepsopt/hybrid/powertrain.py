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
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .. import phases
from ..errors import InfeasibleError, InputError
from ..physics import generator, motor, powertrain, propeller
from ..physics.powertrain import envelope_wheel_force
from .bus import EMS, RULES, DCBus, Ledger  # noqa: F401 (their home; re-exported)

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



class Powertrain(DCBus):
    """The vehicle's series-hybrid powertrain stepping through a mission under an EMS: the segments (a
    speed cycle on land, a water crossing, an egress, a rest) on the :class:`DCBus`."""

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

    def egress(self, problem_name: str, law: str = "envelope") -> float:
        """Climb out of the water as an egress problem (``problem_name``: its slipway, distances and start) with
        this vehicle: by the full-envelope law (the paper's policy) or the time-optimal solution (``optimal``,
        an IPOPT solve). Steps the battery and generator through the run's samples with the egress phases'
        electrical power (through the same loss model as the rest of the mission, ``motor_losses``), the shaft's
        share of it from the run's shaft power; the vehicle leaves at the run's final speed.
        Returns the egress time (s); an egress the vehicle cannot climb is an :class:`InputError`."""
        from ..egress import EgressSolver, parameter_vector
        from ..problems import load_problem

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
#: the step (s) an egress segment's run is resampled to for the battery and the generator
EGRESS_STEP_S = 0.25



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
