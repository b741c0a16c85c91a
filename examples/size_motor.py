"""Size a motor and check it: the lightest motor torque and wheel gear that clear a 12 deg slipway within 2.5 s
and reach 50 km/h on the road, by co-design, then re-solved and simulated at the sized design.

Run: ``python examples/size_motor.py`` (about 15 s).
"""

from pathlib import Path

from hepsopt import Sizer, load_sizing

SPEC = """kind = "sizing"
name = "example_motor"
[design.max_torque_nm]
lower = 20.0
upper = 200.0
start = 100.0
[design.wheel_gear_ratio]
lower = 4.0
upper = 20.0
start = 8.0
[[requirements]]
name = "slipway"
kind = "transient"
problem = "paper_transition"
parameters = { slipway_angle_deg = 12.0 }
max_time_s = 2.5
[[requirements]]
name = "road_top_speed"
kind = "top_speed_land"
min_speed_kmh = 50.0
power = "peak"
"""

path = Path("results/examples/example_motor.toml")
path.parent.mkdir(parents=True, exist_ok=True)
path.write_text(SPEC)
result = Sizer(load_sizing(str(path))).run(grid=False)
print(f"{result.status}: motor {result.motor_mass_kg:.2f} kg, " + ", ".join(
    f"{k} = {v:.4g}" for k, v in result.design.items()))
for req in result.requirements:
    print(f"  {req.name}: {req.value:.4g} {req.unit} against {req.limit:.4g} (margin {100 * req.margin:+.3f} %, "
          f"{'binding' if req.binding else 'slack'}; {req.check})")
# every requirement is met by the independent re-solve or simulation at the sized design, and one binds
assert result.status == "optimal"
assert all(req.margin >= -1e-4 for req in result.requirements)
assert any(req.binding for req in result.requirements)
