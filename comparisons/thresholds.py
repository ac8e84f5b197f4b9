"""The significance level every verdict and every gate on a fit uses (one place, below the
fits, the material and the claims alike)."""

#: a test fails at p below this: 0.0027, the two-sided tail of a normal beyond 3 sigma (a
#: single z fails at |z| > 3, a chi-square at the same tail probability)
P_FAIL = 0.0027
