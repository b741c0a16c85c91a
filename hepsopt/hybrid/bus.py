"""The series hybrid's DC bus: the battery and the engine-generator under an energy management, stepped by the
power a motor asks of them, and the ledger that closes the energy balance (:class:`DCBus`, :class:`Ledger`).

The rules (:data:`RULES`) set the generator's power each step: the paper's thermostat, a power follower, or a
given schedule (the optimal EMS's, :mod:`hepsopt.hybrid.ems`); the battery (:mod:`hepsopt.physics.battery`) and
the generator (:mod:`hepsopt.physics.generator`) share the rest. :class:`hepsopt.hybrid.powertrain.Powertrain`
adds the vehicle that asks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..physics import battery, generator
from ..physics.model_vehicle import effective_vehicle
from ..physics.options import ModelOptions
from ..vehicle import Vehicle

EMS = ("thermostat", "follower", "optimal")
#: what a :class:`Powertrain` steps itself: the two rules, and a given generator schedule (the optimal EMS's)
RULES = ("thermostat", "follower", "schedule")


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



class DCBus:
    """The battery and the generator on the DC bus, stepped under an EMS; the vehicle's state that the
    segments advance (``t``, ``v``) and the :class:`Ledger`."""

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

