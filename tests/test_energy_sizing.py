"""Sizing the energy side: battery and generator for a required range, by co-design and by a swarm."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hepsopt.errors import InputError
from hepsopt.hybrid import Powertrain, drive_mission, mission_summary
from hepsopt.hybrid.energy_sizing import load_range_sizing, range_demand, range_mission, size_range, thermostat_run


def test_the_swarms_thermostat_is_the_simulators():
    """The swarm's fast thermostat over the range demand is the full simulator's thermostat: at the packaged
    design from a low charge (the engine starts, the crossing charges), the same fuel and SOC to 1e-9."""
    spec = load_range_sizing("size_range").with_values({"land_km": 20.0, "water_km": 4.0})
    veh = spec.vehicle().replace(soc_initial=0.4)
    opts = spec.options()
    demand = range_demand(spec, veh, opts)
    fast = thermostat_run(demand, spec, veh, veh.battery_capacity_kwh, veh.generator_power_kw)
    full = mission_summary(drive_mission(range_mission(spec), Powertrain(veh, opts, "thermostat")))
    assert full["engine_starts"] >= 1 and fast["violation"] == 0.0
    assert fast["fuel_kg"] == pytest.approx(full["fuel_kg"], rel=1e-9)
    assert fast["soc_min"] == pytest.approx(full["soc_min"], abs=1e-9)
    assert fast["soc_final"] == pytest.approx(full["soc_final"], abs=1e-9)
    # the demand's mass sensitivity: on the level road f m g + the inertia, so more mass, more power on average
    assert float((demand.dpdm * demand.dt).sum()) > 0.0


@pytest.mark.slow
def test_gradient_co_design_against_the_swarm(tmp_path):
    """A short range (6 km of WLTC Low, 1 km of water): the co-design's design is no heavier than the swarm's,
    nor than the swarm's design with the optimal EMS; the pack is the egress's bound by hand (its peak draw on
    the pack's 2C), the generator its least rating; the full simulator replays the schedule at the design's
    mass to the NLP's final SOC (1e-4) and the egress still climbs."""
    spec = load_range_sizing("size_range").with_values({"land_km": 6.0, "water_km": 1.0})
    from dataclasses import replace

    spec = replace(spec, swarm={"popsize": 6, "maxiter": 6, "seed": 1})
    out = size_range(spec)
    g, s = out["gradient"], out["swarm"]
    assert out["status"] == "optimal" and g["status"] == "optimal" and s["status"] == "feasible"
    assert g["objective_kg"] <= s["objective_kg"] + 1e-6
    assert g["objective_kg"] <= s["optimal_ems_objective_kg"] + 1e-6
    c_rate = 20.0 / 10.0  # the packaged pack: 20 kW from 10 kWh
    assert g["battery_capacity_kwh"] == pytest.approx(out["egress_peak_kW"] / c_rate, rel=1e-6)
    assert g["generator_power_kw"] == pytest.approx(spec.bounds["generator_power_kw"][0], rel=1e-6)
    rep = out["verification"]["gradient"]["optimal_replay"]
    assert rep["soc_final_error"] < 1e-4 and rep["energy_balance_rel_error"] < 1e-9
    assert not out["verification"]["gradient"]["egress"]["stalled"]
    assert s["evaluations"] > 30 and g["evaluations"] > 0


def test_energy_sizing_bad_input_is_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('kind = "energy_sizing"\n[design.battery_capacity_kwh]\nlower = 40.0\nupper = 20.0\n')
    with pytest.raises(InputError, match=r"\[design.battery_capacity_kwh\] lower = 40.0, upper = 20.0: allowed"):
        load_range_sizing(str(bad))
    bad.write_text('kind = "energy_sizing"\n[range]\nland_km = -5\n')
    proc = subprocess.run([sys.executable, "-m", "hepsopt", "size", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2 and "land_km = -5: allowed 0 to 10000 km" in proc.stderr
    assert "Traceback" not in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "hepsopt", "size", "size_egress_motor", "--no-swarm"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "--no-swarm is for an energy sizing" in proc.stderr
    # the swarm solves no NLPs: there is nothing for --warm-start to continue
    proc = subprocess.run([sys.executable, "-m", "hepsopt", "size", "size_range", "--warm-start"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "--warm-start size the motor" in proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_size_cli_writes_the_energy_sizing(tmp_path):
    spec = tmp_path / "tiny.toml"
    spec.write_text('kind = "energy_sizing"\nname = "tiny"\n[range]\nland_km = 3.0\nwater_km = 0.5\n'
                    'egress = "min_time_egress"\n')
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "hepsopt", "size", str(spec), "--no-swarm", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    data = json.loads((out / "energy_sizing.json").read_text())
    assert data["status"] == "optimal" and "swarm" not in data
    assert data["gradient"]["battery_capacity_kwh"] > 0 and (out / "design_space.png").stat().st_size > 10_000
    assert "gradient (IPOPT co-design, optimal EMS)" in proc.stdout
