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
# **What you will learn.** How every claim of the paper holds up in this reproduction, and how
# sure we can be: one row per claim (the ten rows of the paper's results, split where a claim has
# several parts), with the paper's values, ours (mean with its 95 % interval; falls as *k of n*),
# the difference with its interval, a named test, Holm's correction across all claims, and a
# verdict a reviewer can check: `agrees`, `disagrees` or `inconclusive`. Then every difference in one
# forest plot, and which settling-time verdicts depend on the settling band. Nothing is simulated
# here: the notebook reads the per-trial tables that notebooks 07 to 12 wrote (`data/results/*.csv`
# after a full run; the fast-mode cache after a fast run, so fast runs never touch the shipped
# results).
#
# **How long it takes.** About half a minute in full mode (the bootstrap of the four largest-push
# claims, 1999 resamples each), a few seconds in fast mode. The tables it reads took about 2 hours
# of a 2-core machine to make in full (notebooks 07 to 12, measured; the README's timing table).

# %% tags=["parameters"]
from go1study import experiments, fastmode

#: Said beside the folder the tables are read from.
MODE_NOTE = fastmode.pick("", " (fast mode: smoke-test numbers)")
#: Bootstrap resamples of the largest-push claims (their p-values are no smaller than 1 / (resamples + 1)).
CURVE_RESAMPLES = fastmode.pick(1999, 199)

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
# commit, in which mode, and how many trials. A missing table makes its claims `inconclusive`, and
# their reason names the notebook that makes it.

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
# One row per claim. How to read it:
#
# * **paper_says**: the paper's direction in words; **paper_rl / paper_mpc**: its numbers or statements;
# * **ours_rl / ours_mpc**: mean [95 % t interval] over trials; falls and recoveries as *k of n*; the
#   largest push as the force at 50 % survival [cluster-bootstrap interval]; a settling time that
#   never settles counts as the whole window. **n_rl / n_mpc**: trials (RL pooled over its trained
#   policies; each policy on its own in `rl_by_policy`);
# * **compared, diff [diff_ci_low, diff_ci_high]**: the difference tested (RL − MPC for most rows; RL
#   on one ground against RL on another for the terrain rows, where the paper tested RL only) and
#   its 95 % interval;
# * **test_name, p_value, p_holm**: the named test, its p-value, and Holm's adjustment over every
#   claim, which keeps the chance of any false verdict at 5 %;
# * **verdict**: `agrees` when the difference has the paper's sign and p_holm <= 0.05, `disagrees`
#   when it has the opposite sign with p_holm <= 0.05, `inconclusive` otherwise. The rows "both
#   controllers recover" are counts: `agrees` only when no trial fell. **why** says it in a sentence.
#
# Response metrics (deviation, overshoot, settling time) come only from trials that did not fall;
# the falls are their own rows. The paper calls MPC's ±y response a "smaller deviation (larger
# overshoot)", which contradicts itself, so both readings are rows (4b-i / 4b-ii, 4e-i / 4e-ii):
# at most one of each pair can agree.

# %%
claims = experiments.claims_table(tables, curve_resamples=CURVE_RESAMPLES)
print("wrote", experiments.write_results("claims", claims))
claims[["claim", "metric", "paper_says", "ours_rl", "ours_mpc", "n_rl", "n_mpc", "diff", "diff_ci_low",
        "diff_ci_high", "test_name", "p_value", "p_holm", "verdict"]]

# %%
verdicts = claims["verdict"].value_counts().reindex(list(experiments.VERDICTS), fill_value=0)
verdicts.rename("claims").to_frame()

# %% [markdown]
# Where the table falls short of the study's bars (at least 10 trials a side, a p-value wherever
# both sides have numbers); empty when it meets them all:

# %%
experiments.bar_problems(claims)

# %% [markdown]
# ## Why each verdict
#
# The reason in one sentence, and what else the data says (the paper's own procedure for the
# largest push, skids, joints in the order of their use, how many trials never settled):

# %%
claims[["claim", "why", "notes"]]

# %% [markdown]
# ## Every difference at a glance
#
# Each claim's difference with its 95 % interval. The units differ from row to row, so each is
# drawn in % of its reference side's mean (the MPC's, or the right-hand side's), and counts in
# percentage points. The colour is the paper's direction (blue: the left-hand side lower, red:
# higher, grey: no falls); an interval entirely on the paper's side of zero is an agreement.

# %%
fig = experiments.forest_plot(claims)
plt.show()

# %% [markdown]
# ## Does the settling band change a verdict?
#
# A settling time depends on the band that counts as settled. Every settling-time verdict again,
# for bands of 0.05, 0.1 and 0.2 m/s, the other claims kept in Holm's family; `changes` marks a
# verdict that depends on the band.

# %%
sensitivity = experiments.settling_sensitivity(tables, base=claims, curve_resamples=CURVE_RESAMPLES)
sensitivity

# %% [markdown]
# ## One trained policy or several
#
# The RL result belongs to the training recipe, not to one run of it: each trained policy's value
# (pooled in the table above), so that the policy-to-policy spread is in sight.

# %%
claims[["claim", "metric", "rl_by_policy"]]

# %% [markdown]
# ## What differs from the paper's setup
#
# Written beside each claim it bears on (`differs_from_paper`); here each difference with its claims:

# %%
pd.DataFrame([{"difference": text, "claims": ", ".join(c.id for c in experiments.CLAIMS if key in c.differs)}
              for key, text in experiments.DIFFERENCES.items()])

# %% [markdown]
# ## Try it
#
# 1. Be stricter: `experiments.claims_table(tables, alpha=0.01)`. Predict which verdicts turn
#    `inconclusive` before you run it, then compare.
# 2. Claims 10a, 10b and 10c read "knee-dominant" three ways (the knee's share of the torque, the
#    knee against the hip within RL, the knee's share of the motion). Where they disagree, which is
#    closer to what the paper plotted (read its joint-usage paragraph)?
# 3. In the sensitivity table, which verdicts change at 0.05 m/s? Why would a narrow band penalize
#    the controller whose CoM velocity oscillates more within a stride?

# %% [markdown] tags=["solution"]
# ### Solutions
#
# 1. At α = 0.01 the claims whose Holm-corrected p lies between 0.01 and 0.05 turn
#    `inconclusive`; those with large effects on many trials keep their verdict (the table lists
#    only the verdicts that change).
# 2. The paper plots joint motion (each joint's command over time), so 10c (the knee's share of
#    the motion) and 10b (knee against hip amplitude within RL) are closer to its reading than 10a,
#    the share of torque, which is high for any gait because the knees carry the weight.
# 3. The verdicts with `changes` set depend on the band: a band narrower than the within-stride
#    swing of the CoM velocity is never entered for good, which penalizes the controller whose
#    velocity oscillates more within a stride.

# %% tags=["solution"]
strict = experiments.claims_table(tables, alpha=0.01, curve_resamples=CURVE_RESAMPLES)
verdicts = claims[["claim", "metric", "p_holm", "verdict"]].merge(strict[["claim", "verdict"]], on="claim",
                                                                  suffixes=("@0.05", "@0.01"))
display(verdicts[verdicts["verdict@0.05"] != verdicts["verdict@0.01"]])
display(claims.set_index("claim").loc[["10a", "10b", "10c"], ["metric", "ours_rl", "ours_mpc", "verdict"]])
sensitivity[sensitivity["changes"]]
