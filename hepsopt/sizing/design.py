"""The design map of a sizing: the design variables into each requirement's vehicle, the mass model, and the
steady-state requirements as rows of the design (:class:`DesignMap`, a part of
:class:`hepsopt.sizing.sizer.Sizer`)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from .. import phases
from ..egress import phases as egress_phases
from ..physics import propeller
from ..physics.model_vehicle import effective_vehicle
from ..physics.powertrain import propeller_motor
from ..vehicle import NAMES, Vehicle
from .result import (
    _FORCE,
    _KMH,
    _OMEGA,
    _POWER_ROW,
    _TORQUE_ROW,
)
from .spec import LOW_GEAR, Requirement


class DesignMap:
    """The design map's part of :class:`~hepsopt.sizing.sizer.Sizer`."""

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
