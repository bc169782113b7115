"""A tour of flapsweep from Python, as a biomechanist would use it on a robofly-sized wing:

1. the wing's morphology;
2. the model's force coefficients fitted to a measured force trace;
3. a design space swept into an xarray Dataset, a map slice drawn with matplotlib;
4. the lift–power Pareto front of the design space;
5. which parameters matter: Sobol' indices.

Run it from any folder (the figures are written there):

    pip install ./python matplotlib      # from the repository's root
    python examples/python/tour.py

The "measured" forces here are the model's own with other coefficients plus noise (the
repository ships no force recording), so step 2 shows the fit recovering known values.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import flapsweep as fs  # noqa: E402

HERE = Path(__file__).resolve().parent
EXAMPLES = HERE.parent

# 1. The wing.
wing = fs.wing("robofly")
print(f"robofly wing: R = {wing['length_m'] * 1e3:.0f} mm, S = {wing['area_m2'] * 1e4:.1f} cm², "
      f"r̂2 = {wing['r2_hat']:.3f}")

# 2. A fit. The spec is one wingbeat in the measurement's kinematics, with the lift and drag
# curves of SD02 eq. 4–5 in the form C_L = c0 + c1 sin(2.13α − 7.2°) (dickinson-form).
spec = fs.Spec.load(EXAMPLES / "trace-robofly.toml").with_(
    translational="dickinson-form", rotational="constant")
truth = spec.with_(lift_coefficients=[0.3, 1.45], drag_coefficients=[1.8, -1.45],
                   rotational_coefficient=1.7)
measured = fs.trace(truth)
rng = np.random.default_rng(1)
noise = 0.005 * float(np.abs(measured["force_z"]).max())
forces = pd.DataFrame({
    "t_s": measured["t"].values,
    **{f"f{c}_N": measured[f"force_{c}"].values + rng.normal(0, noise, measured.sizes["t"])
       for c in "xyz"},
})
fit = fs.fit(spec, forces, free=["lift_coefficients", "drag_coefficients",
                                 "rotational_coefficient"])
print("\nfitted coefficients (true: [0.3, 1.45], [1.8, -1.45], 1.7):")
for key, value in fit.coefficients.items():
    print(f"  {key:<24} {value}  ± {fit.standard_errors[key]}")
print(f"  r² = {fit.r2['total']:.4f}, k_forces = {fit.k_forces:.4f}")
print(fit)  # the [model] lines to paste into the spec

# 3. A design space: stroke amplitude × angle of attack × rotation axis, in memory.
design = fit.spec.with_(
    stroke_amplitude_deg={"from": 80, "to": 180, "steps": 21},
    alpha_mid_deg={"from": 10, "to": 70, "steps": 25},
    axis=[0.1, 0.25, 0.4],
    time_samples=64, blade_elements=16,
)
ds = fs.sweep(design, backend="cpu")
print(f"\nswept {design.combinations} designs: {dict(ds.sizes)}")
slice_ = ds.lift_mean.sel(axis=0.25)
fig, ax = plt.subplots(figsize=(6, 4))
slice_.plot.contourf(ax=ax, x="stroke_amplitude_deg", y="alpha_mid_deg", levels=20)
ax.set_title("mean lift at x̂0 = 0.25")
fig.tight_layout()
fig.savefig("lift-map.png", dpi=120)
print("wrote lift-map.png")

# 4. The lift–power front, from the same sweep reduced as it streams (no dense map).
answers = fs.sweep(design, backend="cpu", pareto="max:lift_mean,min:power_mean")
# The answers are the command line's CSV files as DataFrames: columns `name [unit]`.
front = answers.pareto.sort_values("power_mean [W]")
fig, ax = plt.subplots(figsize=(5, 4))
ax.scatter(ds.power_mean.values.ravel(), ds.lift_mean.values.ravel(), s=2, c="0.7",
           label="designs")
ax.plot(front["power_mean [W]"], front["lift_mean [N]"], "o-", c="tab:red", ms=3, label="Pareto front")
ax.set_xlabel("mean power (W)")
ax.set_ylabel("mean lift (N)")
ax.legend()
fig.tight_layout()
fig.savefig("pareto.png", dpi=120)
print(f"wrote pareto.png ({len(front)} designs on the front)")

# 5. Sobol' indices of mean lift and power over the same ranges.
indices = fs.sensitivity(design.with_(axis={"from": 0.1, "to": 0.4, "steps": 4}),
                         ["lift_mean", "power_mean"], n=256, backend="cpu")
print("\nSobol' indices (95 % intervals):")
print(indices.round(3).to_string())
