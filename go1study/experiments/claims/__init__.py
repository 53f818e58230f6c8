"""The paper's claims, each put to a named test on our results tables: the study's final table.

* :mod:`~go1study.experiments.claims.catalogue`: the paper's numbers (:data:`PAPER`), what
  differs from its setup (:data:`DIFFERENCES`) and every claim as a :class:`Claim` (:data:`CLAIMS`);
* :mod:`~go1study.experiments.claims.evaluate`: one claim put to its test (:func:`evaluate_claim`):
  both sides as mean [95 % interval], the difference with its interval and the p-value;
* :mod:`~go1study.experiments.claims.table`: :func:`claims_table` (Holm's correction across the
  claims, a verdict and its reason per row), :func:`settling_sensitivity` and :func:`bar_problems`;
* :mod:`~go1study.experiments.claims.forest`: :func:`forest_plot`, every difference with its interval.

Response metrics (deviation, overshoot, settling) come only from trials that did not fall;
the falls are their own rows.
"""

from go1study.experiments.claims.catalogue import CLAIMS, DIFFERENCES, PAPER, TESTS, Claim
from go1study.experiments.claims.evaluate import band_column, evaluate_claim
from go1study.experiments.claims.forest import forest_plot
from go1study.experiments.claims.table import (
    COLUMNS,
    VERDICTS,
    bar_problems,
    claims_table,
    settling_sensitivity,
)
from go1study.experiments.results import RESULT_TABLES, load_results

__all__ = ["CLAIMS", "COLUMNS", "DIFFERENCES", "PAPER", "RESULT_TABLES", "TESTS", "VERDICTS", "Claim",
           "band_column", "bar_problems", "claims_table", "evaluate_claim", "forest_plot", "load_results",
           "settling_sensitivity"]
