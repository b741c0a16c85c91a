"""A mission with the three energy managements compared: the paper's thermostat, a load follower, and the
optimal EMS taken to each rule's own final SOC (so that the fuel can be compared).

Run: ``python examples/mission_ems.py`` (about 30 s).
"""

from hepsopt import load_vehicle, model_options
from hepsopt.hybrid import load_mission, mission_summary, run_mission
from hepsopt.hybrid.ems import optimal_mission

mission, vehicle, options = load_mission("lake_tour"), load_vehicle(), model_options("consistent")
print(f"{'EMS':<38} {'fuel (kg)':>9} {'final SOC':>9}")
for rule in ("thermostat", "follower"):
    m = mission_summary(run_mission(mission, vehicle, options, rule))
    pt, _ = optimal_mission(mission, vehicle, options, m["soc_final"])
    best = mission_summary(pt)
    print(f"{rule:<38} {m['fuel_kg']:>9.3f} {m['soc_final']:>9.3f}")
    label = f"optimal, to the {rule}'s final SOC"
    print(f"{label:<38} {best['fuel_kg']:>9.3f} {best['soc_final']:>9.3f}")
    # the optimum is a lower bound of every on/off strategy to the same final SOC; every ledger balances
    assert best["fuel_kg"] <= m["fuel_kg"] and abs(best["soc_final"] - m["soc_final"]) < 1e-6
    assert max(m["energy_balance_rel_error"], best["energy_balance_rel_error"]) < 1e-9
