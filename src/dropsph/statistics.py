"""Statistics of ensembles: a sample's mean with its 95 % confidence interval, and the difference of
two samples' means with Welch's interval.

For ``n`` finite values ``y_k`` of one quantity (one per ensemble member):

    mean = (1/n) sum y_k,   s = sqrt(sum (y_k - mean)^2 / (n - 1)),   sem = s / sqrt(n),
    95 % interval = mean -+ t_{0.975, n-1} sem          (Student's t, two-sided)

and for two samples ``a``, ``b`` (Welch 1947; Welch-Satterthwaite degrees of freedom)

    d = mean_a - mean_b,   se = sqrt(s_a^2/n_a + s_b^2/n_b),   95 % interval = d -+ t_{0.975, nu} se,
    nu = se^4 / ((s_a^2/n_a)^2/(n_a - 1) + (s_b^2/n_b)^2/(n_b - 1)).

Non-finite values (a metric not defined for a member) are left out and ``n`` says how many were used.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats

LEVEL = 0.95


def _finite(values) -> np.ndarray:
    y = np.asarray([v for v in values if v is not None], dtype=float)
    return y[np.isfinite(y)]


def describe(values) -> dict:
    """``n``, ``mean``, ``std`` (n - 1), ``sem`` and the 95 % interval ``ci95`` of the finite
    ``values``; ``std``, ``sem`` and the interval are NaN below two values, ``mean`` below one."""
    y = _finite(values)
    n = int(y.size)
    nan = float("nan")
    if n == 0:
        return {"n": 0, "mean": nan, "std": nan, "sem": nan, "ci95": [nan, nan]}
    mean = float(y.mean())
    if n < 2:
        return {"n": 1, "mean": mean, "std": nan, "sem": nan, "ci95": [nan, nan]}
    std = float(y.std(ddof=1))
    sem = std / math.sqrt(n)
    half = float(stats.t.ppf(0.5 + LEVEL / 2, n - 1)) * sem
    return {"n": n, "mean": mean, "std": std, "sem": sem, "ci95": [mean - half, mean + half]}


def welch(a, b) -> dict:
    """The difference ``mean(a) - mean(b)`` of the finite values with Welch's 95 % interval
    (``difference``, ``ci95``, ``dof``; module docstring).  Two samples without any spread give
    the exact difference as its interval; fewer than two values on either side give NaN."""
    ya, yb = _finite(a), _finite(b)
    nan = float("nan")
    if ya.size < 2 or yb.size < 2:
        d = float(ya.mean() - yb.mean()) if ya.size and yb.size else nan
        return {"difference": d, "ci95": [nan, nan], "dof": nan}
    d = float(ya.mean() - yb.mean())
    va, vb = ya.var(ddof=1) / ya.size, yb.var(ddof=1) / yb.size
    if va + vb == 0.0:
        return {"difference": d, "ci95": [d, d], "dof": float(ya.size + yb.size - 2)}
    res = stats.ttest_ind(ya, yb, equal_var=False)
    ci = res.confidence_interval(LEVEL)
    return {"difference": d, "ci95": [float(ci.low), float(ci.high)], "dof": float(res.df)}


def excludes_zero(interval, direction: str) -> bool:
    """Whether the interval lies wholly above zero (``direction`` ``">"``) or below it (``"<"``)."""
    low, high = interval
    if not (math.isfinite(low) and math.isfinite(high)):
        return False
    return low > 0.0 if direction == ">" else high < 0.0
