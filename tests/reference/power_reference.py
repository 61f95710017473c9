"""Reference values for tests/core/analysis_power.rs.

Run with statsmodels 0.14.4, pingouin 0.6.1, SciPy 1.17.1 (Python 3.11):
    python3 -m venv /tmp/power-venv
    /tmp/power-venv/bin/pip install statsmodels==0.14.4 pingouin==0.6.1 scipy==1.17.1
    /tmp/power-venv/bin/python tests/reference/power_reference.py
and paste the printed numbers into the tests. Sample sizes are the smallest integer n reaching
the power (the ceiling of the solvers' fractional n).
"""
import math

import pingouin as pg
from statsmodels.stats.power import TTestPower

tt = TTestPower()
print("# paired t: (d_z, n, alpha, power)")
for d, n, alpha in [(0.5, 20, 0.05), (0.3, 50, 0.05), (1.2, 5, 0.05), (0.8, 12, 0.01),
                    (-0.5, 20, 0.05), (0.1, 400, 0.05), (2.0, 3, 0.05)]:
    p = tt.power(effect_size=d, nobs=n, alpha=alpha, alternative="two-sided")
    print(f"({d}, {n}, {alpha}, {p!r}),")
print("# paired t: (d_z, alpha, target power, n)")
for d, alpha, target in [(0.5, 0.05, 0.8), (0.5, 0.05, 0.9), (0.3, 0.05, 0.8), (1.0, 0.05, 0.8),
                         (0.2, 0.05, 0.9), (0.8, 0.0167, 0.8), (2.5, 0.05, 0.8)]:
    n = tt.solve_power(effect_size=d, alpha=alpha, power=target, alternative="two-sided")
    print(f"({d}, {alpha}, {target}, {math.ceil(n)}),  # {n!r}")

print("# RM-ANOVA: (f, k, n, alpha, power); pingouin takes eta^2 = f^2 / (1 + f^2)")
for f, k, n, alpha in [(0.25, 3, 20, 0.05), (0.4, 4, 12, 0.05), (0.1, 3, 100, 0.05),
                       (0.6, 5, 6, 0.05), (0.25, 2, 30, 0.05)]:
    eta = f * f / (1 + f * f)
    p = pg.power_rm_anova(eta_squared=eta, m=k, n=n, alpha=alpha, corr=0)
    print(f"({f}, {k}, {n}, {alpha}, {p!r}),")
print("# RM-ANOVA: (f, k, alpha, target power, n)")
for f, k, target in [(0.25, 3, 0.8), (0.25, 3, 0.9), (0.4, 4, 0.8), (0.1, 3, 0.8), (0.6, 5, 0.9)]:
    eta = f * f / (1 + f * f)
    n = pg.power_rm_anova(eta_squared=eta, m=k, power=target, alpha=0.05, corr=0)
    print(f"({f}, {k}, 0.05, {target}, {math.ceil(n)}),  # {n!r}")
