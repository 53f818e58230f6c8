# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python (go1study)
#     language: python
#     name: go1study
# ---

# %% [markdown]
# # 13 · Results: the paper's claims, one by one
#
# **What you will learn.** How every claim of the paper holds up in this reproduction: one row per
# claim (the ten rows of the paper's results, split where a claim has several parts), with the
# paper's RL and MPC values, ours (mean ± standard deviation over seeds, with the number of trials)
# and a verdict. Nothing is simulated here: the notebook reads the per-trial tables that notebooks
# 07 to 12 wrote (`data/results/*.csv` after a full run; the fast-mode cache after a fast run, so
# fast runs never touch the shipped results).
#
# **How long it takes.** A few seconds, in full and in fast mode. The tables it reads take about
# 2 hours of a 2-core machine to make in full (an estimate; see each notebook's first cell).

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: Said beside the folder the tables are read from.
MODE_NOTE = fastmode.pick("", " (fast mode: smoke-test numbers)")

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

sns.set_theme(style="whitegrid")
pd.set_option("display.max_colwidth", 80)
print(f"reading results from {experiments.results_dir()}{MODE_NOTE}")

# %% [markdown]
# ## What there is to read
#
# Each table, the notebook that writes it, and the record written beside it: when, from which
# commit, in which mode, and how many trials. A missing table makes its claims "not run".

# %%
tables = experiments.load_results()
records = []
for name, table in tables.items():
    record = experiments.read_results_record(name) or {}
    records.append({"table": name, "notebook": experiments.RESULT_TABLES[name], "rows": None if table is None
                    else len(table), "written_at": record.get("written_at"), "git_commit": record.get("git_commit"),
                    "fast_mode": record.get("fast_mode")})
pd.DataFrame(records).astype({"rows": "Int64"})

# %% [markdown]
# ## The claims table
#
# How to read a row:
#
# * **paper RL / paper MPC**: the paper's number, or its statement where it gives none;
# * **ours RL / ours MPC**: mean ± standard deviation over trials (`n` trials; `∞` counts a
#   settling time still outside its band at the end of the window, left out of the mean);
# * **test**: the ordering the paper reports, as a comparison of our means (for the terrain rows, RL
#   on one ground against RL on another, since the paper tested only RL there);
# * **verdict**: `agrees` when our means are ordered as the paper's are, `disagrees` when they are
#   reversed; `(within noise)` when, with two or more trials a side, the difference is under twice its
#   standard error; `(1 trial, no error bar)` when a side has a single trial; `not run` when the
#   table is missing. The verdict is about the direction of each claim, not about matching the
#   paper's magnitudes: compare those in the two value columns.
#
# The definitions behind each metric (overshoot, settling time, position deviation, fall and
# recovery, the cost-of-transport variant) are stated in the notebook that measured it.

# %%
claims = experiments.claims_table(tables)
print("wrote", experiments.write_results("claims", claims))
claims[["claim", "experiment", "metric", "paper RL", "paper MPC", "ours RL", "ours MPC", "test", "verdict"]]

# %%
claims["verdict"].str.extract(r"^(agrees|disagrees|tie|not run)")[0].value_counts().rename("claims").to_frame()

# %% [markdown]
# ## Magnitudes against the paper
#
# For the claims where the paper gives a number for a controller, our mean against the paper's
# (log scales; on the diagonal, ours equals the paper's). Points far off the diagonal are where the
# reproduction's magnitudes differ, whatever the verdict on the ordering.

# %%
numeric = []
for _, row in claims.iterrows():
    for ctrl in ("RL", "MPC"):
        try:
            paper = float(row[f"paper {ctrl}"])
        except ValueError:
            continue
        ours = row[f"ours {ctrl} mean"]
        if np.isfinite(ours) and ours > 0:
            numeric.append({"claim": row["claim"], "controller": ctrl, "paper": paper, "ours": ours})
numeric = pd.DataFrame(numeric, columns=["claim", "controller", "paper", "ours"])
fig, ax = plt.subplots(figsize=(6, 6))
if not numeric.empty:
    colours = experiments.palette(numeric["controller"])
    sns.scatterplot(data=numeric, x="paper", y="ours", hue="controller", palette=colours, s=70, ax=ax)
    for _, r in numeric.iterrows():
        ax.annotate(r["claim"], (r["paper"], r["ours"]), textcoords="offset points", xytext=(5, 3), fontsize=8)
    lo = min(numeric["paper"].min(), numeric["ours"].min()) / 2
    hi = max(numeric["paper"].max(), numeric["ours"].max()) * 2
    ax.plot([lo, hi], [lo, hi], color="gray", linestyle="--", label="ours = paper")
    ax.set(xscale="log", yscale="log", xlim=(lo, hi), ylim=(lo, hi))
    ax.legend(fontsize="small")
ax.set(xlabel="paper value (claim's units)", ylabel="our mean (claim's units)",
       title="Our means against the paper's numbers, per claim")
plt.show()

# %% [markdown]
# ## Try it
#
# 1. Make a verdict stricter: in `experiments.evaluate_claim` the noise check uses twice the standard
#    error. Predict which rows would turn "within noise" at three times, then check by filtering
#    `claims` yourself from the tables in `tables`.
# 2. Rerun notebook 07 with more seeds (`CONFIG = dataclasses.replace(CONFIG, seeds=tuple(range(10)))`)
#    and then this notebook. Which
#    "within noise" verdicts resolve, and which stay?
# 3. Claim 10 has two rows (torque share and motion share). If they disagree, which measure is closer
#    to what the paper plotted (read its joint-usage paragraph), and why?
