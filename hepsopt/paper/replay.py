"""The paper's scenarios, the numbers it reports, and the replay comparison.

Every hepsopt number here comes from a simulation (or a root of the simulated dynamics) with the
given vehicle and model options; the paper's numbers are only the reference column.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from .. import phases
from ..physics import validity
from ..physics.model_vehicle import effective_vehicle
from ..physics.options import ModelOptions
from ..simulate import ControlLaw, Trajectory, parameter_vector, phase_functions, simulate
from ..vehicle import Vehicle

KMH = 1.0 / 3.6
MASSES_KG = (665.0, 730.0, 795.0, 860.0)  # 25, 50, 75, 100 % load
ANGLES_DEG = (10.0, 15.0, 18.0, 20.0)
TRANSITION_U0_M_S = 0.5
TRANSITION_END_M = 2.391

_T2 = [[2.64, 2.45, 2.35, 2.28], [2.55, 2.36, 2.25, 2.19], [2.46, 2.27, 2.16, 2.09], [2.38, 2.19, 2.08, 2.01]]
_T3 = [[6516.40, 6205.17, 5971.48, 5794.10], [6499.06, 6176.35, 5934.33, 5750.85],
       [6482.36, 6148.46, 5898.51, 5709.11], [6466.18, 6121.55, 5863.79, 5668.70]]
_T4 = [[1925.53, 2295.68, 2516.87, 2661.97], [2033.56, 2439.41, 2681.86, 2842.72],
       [2140.23, 2582.34, 2847.36, 3013.58], [2245.78, 2724.70, 3012.80, 3204.84]]
_T5 = [[1151.60, 1436.60, 1616.76, 1745.20], [1138.95, 1417.49, 1593.65, 1719.17],
       [1128.50, 1401.27, 1573.64, 1696.50], [1119.92, 1387.37, 1556.38, 1676.83]]
_T6 = [[6.161, 6.725, 7.023, 7.210], [6.203, 6.793, 7.104, 7.299], [6.250, 6.864, 7.187, 7.387],
       [6.299, 6.937, 7.269, 7.475]]

#: Tables 2-6: name -> (unit, grid[mass][angle], description)
TABLES: dict[str, tuple[str, str, list[list[float]], str]] = {
    "table2": ("u_end", "m/s", _T2, "speed at s = 2.391 m"),
    "table3": ("F_c_s0", "N", _T3, "mechanical resistance F_c at s = 0"),
    "table4": ("F_c_end", "N", _T4, "mechanical resistance F_c at s = 2.391 m"),
    "table5": ("R_max", "N", _T5, "maximum hydrodynamic resistance"),
    "table6": ("P_req_max", "kW", _T6, "maximum required power"),
}


def _mkey(m: float) -> str:
    return f"m{int(round(m))}"


def _tkey(theta: float) -> str:
    return f"theta{int(round(theta))}"


#: The numbers of the text of sections 3.1-3.3 and the conclusion: quantity -> (unit, value, note)
TEXT_NUMBERS: dict[str, tuple[str, float, str]] = {
    **{f"land.t_0_60.{_mkey(m)}": ("s", t, "time 0-60 km/h (sec. 3.1)")
       for m, t in zip(MASSES_KG, (20, 22, 25, 28), strict=True)},
    **{f"land.t_0_15.{_mkey(m)}": ("s", t, "time 0-15 km/h (sec. 3.1)")
       for m, t in zip(MASSES_KG, (1.8, 2.0, 2.5, 2.8), strict=True)},
    "land.d_0_60.m860": ("m", 350.0, "distance 0-60 km/h, full load (sec. 3.1)"),
    "land.d_0_60.m665": ("m", 400.0, "'nearly 400 m' at 25 % load (sec. 3.1)"),
    "land.a_peak.m860": ("m/s2", 1.52, "peak acceleration, full load (Fig 10)"),
    "land.a_peak.m665": ("m/s2", 2.1, "peak acceleration, 25 % load (Fig 10)"),
    "land.v_top.m860": ("km/h", 65.0, "level top speed (Fig 11)"),
    "land.v_grade10.m860": ("km/h", 30.0, "top speed on a 10 % grade (Fig 11)"),
    "land.v_grade35.m860": ("km/h", 10.0, "top speed on a 30-40 % grade (Fig 11)"),
    "land.v_grade100.m860": ("km/h", 4.2, "top speed on a 100 % grade, full load (Fig 11)"),
    "land.v_grade100.m665": ("km/h", 6.2, "top speed on a 100 % grade, 25 % load (Fig 11)"),
    **{f"water.v_top.{_mkey(m)}": ("km/h", 8.7, "water top speed (sec. 3.2)") for m in MASSES_KG},
    **{f"water.t_top.{_mkey(m)}": ("s", t, "time to the water top speed (sec. 3.2)")
       for m, t in zip(MASSES_KG, (6, 7, 8, 11), strict=True)},
    "water.d_top.m860": ("m", 43.0, "distance to the water top speed, full load (sec. 3.2)"),
    "water.t_0_6.m860": ("s", 3.0, "time to 6 km/h in water, full load ('2-3 s')"),
    "water.t_0_6.m665": ("s", 2.0, "time to 6 km/h in water, 25 % load ('2-3 s')"),
    "transition.d_max.m860.theta20": ("m", 0.685, "draft at the slipway toe (sec. 3.3.1)"),
    "transition.t_end.m860.theta20": ("s", 6.4, "time to clear the 20 deg slipway (conclusion)"),
    "transition.s_R_max.m860.theta20": ("m", 0.5, "where R peaks, s = 0.4-0.6 m (sec. 3.3.3)"),
    "transition.s_R_max.m665.theta10": ("m", 0.5, "where R peaks, s = 0.4-0.6 m (sec. 3.3.3)"),
    "transition.s_P_max.m860.theta20": ("m", 1.6, "where P_req peaks, s = 1.4-1.8 m (sec. 3.3.4)"),
    "transition.s_P_max.m665.theta10": ("m", 1.6, "where P_req peaks, s = 1.4-1.8 m (sec. 3.3.4)"),
    "transition.P_req_s0.m860.theta10": ("kW", 3.6, "P_req at s = 0, 3.4-3.6 kW, higher at 10 deg"),
    "transition.P_req_s0.m860.theta20": ("kW", 3.4, "P_req at s = 0, 3.4-3.6 kW, lower at 20 deg"),
}


@dataclass
class ReplayResult:
    """Trajectories and derived numbers of a replay; ``numbers`` maps quantity -> hepsopt value."""

    numbers: dict[str, float] = field(default_factory=dict)
    trajectories: dict[str, Trajectory] = field(default_factory=dict)
    curves: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: the vehicle masses (kg) the scenarios were run at (the paper's four by default)
    masses: tuple[float, ...] = MASSES_KG

    def validity(self) -> list[dict[str, Any]]:
        """One entry per empirical-model quantity that left its range in any trajectory (the worst)."""
        entries = []
        for case, tr in self.trajectories.items():
            for e in tr.validity():
                e["where"]["case"] = case
                entries.append(e)
        return validity.merge(entries)


def acceleration(phase: str, vehicle: Vehicle, options: ModelOptions, v: float, angle_rad: float = 0.0,
                 s: float = 0.0) -> float:
    """Acceleration (m/s2) under the envelope law at speed ``v`` (m/s)."""
    _, _, _, closed, _ = phase_functions(phase, options)
    return float(closed([s, v, 0.0, 0.0, float(vehicle.initial_winding_temperature),
                         float(vehicle.initial_housing_temperature)],
                        parameter_vector(vehicle, angle_rad))[1])


def top_speed(phase: str, vehicle: Vehicle, options: ModelOptions, angle_rad: float = 0.0,
              v_max: float = 60.0) -> float:
    """Speed (m/s) where the envelope force balances the resistance (NaN if none below ``v_max``)."""
    lo = 0.05
    if acceleration(phase, vehicle, options, lo, angle_rad) <= 0.0:
        return float("nan")
    if acceleration(phase, vehicle, options, v_max, angle_rad) > 0.0:
        return float("nan")
    return brentq(lambda v: acceleration(phase, vehicle, options, v, angle_rad), lo, v_max, xtol=1e-10)


def max_grade(vehicle: Vehicle, options: ModelOptions, v: float) -> float:
    """Largest grade angle (rad) the vehicle holds at steady speed ``v`` (m/s) on land."""
    cap = options.gradeability_traction == "envelope"
    vehicle = effective_vehicle(vehicle, options)

    def excess(angle: float) -> float:
        force = phases.land_envelope(v, vehicle, angle, options, torque_cap=cap)
        return float(phases.land_forces(v, force, vehicle, angle, options)["accel"])

    if excess(0.0) <= 0.0:
        return 0.0
    hi = math.radians(85.0)
    if excess(hi) > 0.0:
        return hi
    return brentq(excess, 0.0, hi, xtol=1e-10)


def grade_top_speed(vehicle: Vehicle, options: ModelOptions, grade_percent: float) -> float:
    """Top speed (m/s) on a grade of ``grade_percent`` (tan x 100) under the gradeability law."""
    angle = math.atan(grade_percent / 100.0)
    lo, hi = 0.05, 60.0

    def f(v: float) -> float:
        return max_grade(vehicle, options, v) - angle

    if f(lo) < 0.0:
        return float("nan")
    if f(hi) > 0.0:
        return hi
    return brentq(f, lo, hi, xtol=1e-9)


def transition_law(vehicle: Vehicle, options: ModelOptions, angle_rad: float) -> ControlLaw | None:
    """The control law of the transition replay: None (the simulator's full-envelope wheel force, the paper's)
    or, with the open-water propeller, the egress's full-envelope law (:mod:`hepsopt.egress.phases`), which also
    drives the propeller while it is immersed: in the consistent model the rear wheels carry no load at the
    toe, so the propeller must push the vehicle onto its wheels."""
    if options.propeller_thrust != "open_water":
        return None
    from ..egress import phases as egress_phases

    problem = {"slipway_angle_rad": angle_rad, "start_distance_m": 0.0, "end_distance_m": TRANSITION_END_M,
               "start_speed_m_s": TRANSITION_U0_M_S, "max_time_s": 60.0, "generator_output_W": 0.0}
    p = np.array([*vehicle.to_vector(), *[problem[n] for n in egress_phases.PROBLEM_NAMES]])
    return ControlLaw(egress_phases.egress_phase("transition", options).envelope_law, p)


def replay_transition(vehicle: Vehicle, options: ModelOptions, masses: tuple[float, ...] = MASSES_KG,
                      angles_deg: tuple[float, ...] = ANGLES_DEG, rtol: float = 1e-9) -> ReplayResult:
    """Figs 13-16 and Tables 2-6: from u = 0.5 m/s at s = 0 to s = 2.391 m, for each mass and angle
    (with the control law of :func:`transition_law`)."""
    res = ReplayResult()
    for m in masses:
        for th in angles_deg:
            veh = vehicle.replace(mass_kg=float(m))
            tr = simulate("transition", veh, options, angle_rad=math.radians(th), v0=TRANSITION_U0_M_S,
                          s_end=TRANSITION_END_M, t_end=60.0, rtol=rtol, atol=rtol * 0.1,
                          control=transition_law(veh, options, math.radians(th)))
            key = f"{_mkey(m)}.{_tkey(th)}"
            res.trajectories[f"transition.{key}"] = tr
            o = tr.outputs
            done = tr.status == "distance"
            nan = float("nan")
            res.numbers[f"table2.u_end.{key}"] = float(tr.v[-1]) if done else 0.0
            res.numbers[f"table3.F_c_s0.{key}"] = float(o["F_c"][0])
            res.numbers[f"table4.F_c_end.{key}"] = float(o["F_c"][-1]) if done else nan
            res.numbers[f"table5.R_max.{key}"] = float(o["R"].max())
            res.numbers[f"table6.P_req_max.{key}"] = float(o["P_req"].max()) / 1000.0
            res.numbers[f"transition.d_max.{key}"] = float(o["d_max"][0])
            res.numbers[f"transition.t_end.{key}"] = float(tr.t[-1]) if done else nan
            res.numbers[f"transition.s_R_max.{key}"] = float(tr.s[int(np.argmax(o["R"]))])
            res.numbers[f"transition.s_P_max.{key}"] = float(tr.s[int(np.argmax(o["P_req"]))])
            res.numbers[f"transition.P_req_s0.{key}"] = float(o["P_req"][0]) / 1000.0
            res.numbers[f"transition.s_stall.{key}"] = float(tr.s[-1]) if tr.status == "stalled" else nan
    return res


def replay_land(vehicle: Vehicle, options: ModelOptions, masses: tuple[float, ...] = MASSES_KG) -> ReplayResult:
    """Figs 9-10: level acceleration from rest at four loads; level top speed."""
    res = ReplayResult()
    for m in masses:
        veh = vehicle.replace(mass_kg=float(m))
        tr = simulate("land", veh, options, t_end=90.0, n_out=900)
        res.trajectories[f"land.{_mkey(m)}"] = tr
        k = _mkey(m)
        t60 = tr.time_at_speed(60.0 * KMH)
        res.numbers[f"land.t_0_60.{k}"] = t60
        res.numbers[f"land.t_0_15.{k}"] = tr.time_at_speed(15.0 * KMH)
        res.numbers[f"land.d_0_60.{k}"] = tr.value_at("s", t60) if math.isfinite(t60) else float("nan")
        res.numbers[f"land.a_peak.{k}"] = float(np.max(tr.outputs["accel"]))
        res.numbers[f"land.v_top.{k}"] = top_speed("land", veh, options) / KMH
    return res


def replay_gradeability(vehicle: Vehicle, options: ModelOptions,
                        masses: tuple[float, ...] = MASSES_KG) -> ReplayResult:
    """Fig 11: largest grade (%) against speed at four loads, and top speeds on given grades."""
    res = ReplayResult()
    speeds = np.linspace(2.0, 70.0, 69) * KMH
    for m in masses:
        veh = vehicle.replace(mass_kg=float(m))
        grades = np.array([100.0 * math.tan(max_grade(veh, options, v)) for v in speeds])
        res.curves[f"gradeability.{_mkey(m)}"] = (speeds / KMH, grades)
        k = _mkey(m)
        for g in (10.0, 35.0, 100.0):
            res.numbers[f"land.v_grade{int(g)}.{k}"] = grade_top_speed(veh, options, g) / KMH
    return res


def replay_water(vehicle: Vehicle, options: ModelOptions, masses: tuple[float, ...] = MASSES_KG,
                 top_fraction: float = 0.99) -> ReplayResult:
    """Fig 12: acceleration from rest in still water at four loads.

    The time "to top speed" is taken as the time to ``top_fraction`` of the terminal speed.
    """
    res = ReplayResult()
    for m in masses:
        veh = vehicle.replace(mass_kg=float(m))
        tr = simulate("water", veh, options, t_end=60.0, n_out=900)
        res.trajectories[f"water.{_mkey(m)}"] = tr
        k = _mkey(m)
        vt = top_speed("water", veh, options, v_max=30.0)
        res.numbers[f"water.v_top.{k}"] = vt / KMH
        t_top = tr.time_at_speed(top_fraction * vt) if math.isfinite(vt) else float("nan")
        res.numbers[f"water.t_top.{k}"] = t_top
        res.numbers[f"water.d_top.{k}"] = tr.value_at("s", t_top) if math.isfinite(t_top) else float("nan")
        res.numbers[f"water.t_0_6.{k}"] = tr.time_at_speed(6.0 * KMH)
    return res


SCENARIOS = ("land", "gradeability", "water", "transition")


def replay_paper(vehicle: Vehicle, options: ModelOptions, scenarios: tuple[str, ...] = SCENARIOS,
                 masses: tuple[float, ...] = MASSES_KG) -> ReplayResult:
    """Run the chosen scenarios at ``masses`` (kg; the paper's four by default) and merge their numbers,
    trajectories and curves. The paper's numbers exist at its masses only."""
    runners = {"land": replay_land, "gradeability": replay_gradeability, "water": replay_water,
               "transition": replay_transition}
    out = ReplayResult(masses=tuple(float(m) for m in masses))
    for name in scenarios:
        part = runners[name](vehicle, options, masses=out.masses)
        out.numbers.update(part.numbers)
        out.trajectories.update(part.trajectories)
        out.curves.update(part.curves)
    return out


def reported_numbers() -> dict[str, tuple[str, float, str]]:
    """Every number of Tables 2-6 and of the text: quantity -> (unit, paper value, description)."""
    out: dict[str, tuple[str, float, str]] = {}
    for table, (name, unit, grid, desc) in TABLES.items():
        for i, m in enumerate(MASSES_KG):
            for j, th in enumerate(ANGLES_DEG):
                out[f"{table}.{name}.{_mkey(m)}.{_tkey(th)}"] = (unit, grid[i][j], desc)
    out.update(TEXT_NUMBERS)
    return out


def comparison_rows(numbers: dict[str, float], sources: tuple[str, ...] | None = None
                    ) -> list[tuple[str, str, float, float, float]]:
    """Rows (quantity, unit, paper, hepsopt, rel_error) for every reported number we computed."""
    rows = []
    for q, (unit, paper_value, _) in reported_numbers().items():
        if q not in numbers or (sources is not None and q.split(".")[0] not in sources):
            continue
        ours = numbers[q]
        rel = (ours - paper_value) / paper_value if math.isfinite(ours) else float("nan")
        rows.append((q, unit, paper_value, ours, rel))
    return rows


def summary(rows: list[tuple[str, str, float, float, float]]) -> dict[str, tuple[float, float, int]]:
    """Per source (table2 ... transition): (mean |rel error|, max |rel error|, count); NaN counts as missing."""
    groups: dict[str, list[float]] = {}
    for q, _, _, _, rel in rows:
        groups.setdefault(q.split(".")[0], []).append(abs(rel))
    out = {}
    for k, errs in groups.items():
        arr = np.array(errs)
        finite = arr[np.isfinite(arr)]
        out[k] = (float(finite.mean()) if finite.size else float("nan"),
                  float(finite.max()) if finite.size else float("nan"), int(arr.size))
    return out
