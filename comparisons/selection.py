"""Model selection between fitted models by AIC (and BIC): lower is better; a difference
below 2 is not a preference."""

from __future__ import annotations

from .fitting import FitResult


def compare(results: dict[str, FitResult], criterion: str = "aic") -> dict[str, object]:
    """``{"preferred", "delta", criterion per model}`` for fits of the same data."""
    scores = {name: getattr(r, criterion) for name, r in results.items()}
    best = min(scores, key=scores.get)
    others = [scores[n] for n in scores if n != best]
    delta = (min(others) - scores[best]) if others else float("inf")
    return {"preferred": best, "delta": delta, "decisive": delta >= 2.0,
            **{f"{criterion}_{n}": s for n, s in scores.items()}}
