"""Solve an egress and plot it: the paper's slipway case at 10 deg, minimum time, verified by simulation.

Run: ``python examples/solve_and_plot.py`` (about 5 s); writes ``results/examples/solve_and_plot.png``.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hepsopt import solve_problem  # noqa: E402

problem, vehicle, result, model = solve_problem("paper_transition")
print(f"{problem.name} ({model}): {result.status}, {result.final_time_s:.4f} s "
      f"(the full-envelope law: {result.envelope_time_s:.4f} s), verified to "
      f"{result.verification['max_rel_error']:.1e}")
# the optimum is no slower than the paper's policy, and its replayed controls reproduce it
assert result.final_time_s <= result.envelope_time_s * (1 + 1e-6)
assert result.verification["max_rel_error"] < 1e-4

fig, (ax_v, ax_t) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
for name, out in zip(problem.phases, result.outputs, strict=True):
    ax_v.plot(out["s"], 3.6 * out["v"], label=name)
    ax_t.plot(out["s"], out["T_motor"], label=f"{name}: motor torque")
ax_t.plot(result.outputs[0]["s"], result.outputs[0]["T_max"], "k--", lw=0.8, label="T_max at the motor's speed")
ax_v.set(ylabel="speed (km/h)", title=f"{problem.name}: the minimum-time climb")
ax_t.set(xlabel="distance from the slipway toe s (m)", ylabel="torque (N*m)")
ax_v.legend()
ax_t.legend(fontsize=8)
out_dir = Path("results/examples")
out_dir.mkdir(parents=True, exist_ok=True)
fig.tight_layout()
fig.savefig(out_dir / "solve_and_plot.png", dpi=110)
print(f"wrote {out_dir / 'solve_and_plot.png'}")
