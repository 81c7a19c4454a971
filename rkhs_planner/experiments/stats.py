"""Statistics over scenes: paired tests, a bootstrap ratio interval, and their text."""

from __future__ import annotations

import numpy as np
from scipy import stats as sps


def paired_t(a, b) -> dict:
    """Paired t-test of a against b over scenes (t < 0: a lower), with both means."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    out = {"df": len(a) - 1, "mean_a": float(a.mean()), "mean_b": float(b.mean())}
    if len(a) < 2 or np.allclose(a, b):
        return {**out, "t": 0.0, "p": 1.0}
    res = sps.ttest_rel(a, b)
    return {**out, "t": float(res.statistic), "p": float(res.pvalue)}


def wilcoxon_p(a, b) -> float:
    """Wilcoxon signed-rank p-value (path costs are skewed: a check on the t-test)."""
    d = np.asarray(a, float) - np.asarray(b, float)
    if np.count_nonzero(d) < 2:
        return 1.0
    return float(sps.wilcoxon(d).pvalue)


def t_agrees(test: dict, sign: int, alpha: float) -> bool:
    """The paper's claim 'a lower (sign -1) / higher (+1) than b, p < alpha' holds."""
    return bool(np.sign(test["t"]) == sign and test["p"] < alpha)


def similar(test: dict) -> bool:
    """The paper's 'similar': no paired difference at the 5% level."""
    return bool(test["p"] >= 0.05)


def ratio_ci(num, den, seed: int, n_boot: int = 4000) -> tuple[float, tuple[float, float]]:
    """Ratio of means num/den and a paired bootstrap 95% confidence interval (seeded)."""
    num, den = np.asarray(num, float), np.asarray(den, float)
    if den.sum() <= 0:
        return float("nan"), (float("nan"), float("nan"))
    idx = np.random.default_rng(seed).integers(0, len(num), (n_boot, len(num)))
    top, bottom = num[idx].sum(1), den[idx].sum(1)
    boot = np.where(bottom > 0, top / np.where(bottom > 0, bottom, 1.0), np.inf)
    low = np.percentile(boot, 2.5, method="lower")  # no interpolation: boot may hold inf
    high = np.percentile(boot, 97.5, method="higher")
    return float(num.sum() / den.sum()), (float(low), float(high))


def sem(x) -> float:
    """Standard error of the mean (0 for fewer than two values)."""
    x = np.asarray(x, float)
    return float(x.std(ddof=1) / np.sqrt(x.size)) if x.size > 1 else 0.0


def mean_sem(x, digits: int = 4) -> str:
    """'mean ± s.e.' with `digits` decimals."""
    return f"{np.mean(x):.{digits}f} ± {sem(x):.{digits}f}"


def direction_note(test: dict, sign: int) -> str:
    """Why a t-test row disagrees: the direction, or only the strength of the evidence."""
    if np.sign(test["t"]) == sign:
        return f"Same direction as the paper, weaker evidence (p = {test['p']:.2g})."
    return "Opposite direction to the paper."


def fmt_t(test: dict) -> str:
    """'t(df) = t, p = p'."""
    return f"t({test['df']}) = {test['t']:.2f}, p = {test['p']:.2g}"


def fmt_means(test: dict, digits: int) -> str:
    """The t-test with both means."""
    a, b = test["mean_a"], test["mean_b"]
    return f"{fmt_t(test)}; means {a:.{digits}f} vs {b:.{digits}f}"
