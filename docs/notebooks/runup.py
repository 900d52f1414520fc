# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A run-up through resonance
#
# The hanging machine runs up from rest to 1200 rpm in 20 s, in the linear and in the exact large-motion model (see the documentation's examples gallery).

# %%
import numpy as np
import tubdrum

h = tubdrum.shipped_machine("hanging")
profile = tubdrum.Profile.from_machine(h)     # the file's: 0 -> 1200 rpm in 20 s
t = np.linspace(0.0, 20.0, 40001)
lin = h.simulate(profile, 20.0, t_eval=t, model="linear")
exact = h.simulate(profile, 20.0, t_eval=t, model="nonlinear")
env_lin = lin.envelope("front edge top")
env_exact = exact.envelope("front edge top")
speeds = np.linspace(tubdrum.rpm(20), tubdrum.rpm(1200), 1181)
steady = np.abs(h.unbalance_response(speeds).at("front edge top"))
critical = h.campbell(np.linspace(0, tubdrum.rpm(300), 301)).critical_speeds

# %%
for env, name in ((env_lin, "linear"), (env_exact, "exact")):
    print(f"{name}: peak {env.peak * 1e3:.2f} mm ({env.peak_direction}) at {tubdrum.to_rpm(env.peak_speed):.0f} rpm")
print(lin.linear_validity)

# %%
fig = env_lin.plot()
fig = lin.plot("front edge top")
