"""Reference values for the two-way repeated-measures ANOVA in tests/core/analysis_stats.rs.

Run with statsmodels 0.15.0 and pandas 3.1.2 from PyPI (Python 3.11.7) in a virtual environment
(python3 -m venv /tmp/sm && /tmp/sm/bin/pip install statsmodels pandas):
    /tmp/sm/bin/python tests/reference/anova2_reference.py
and paste the printed numbers (repr, 17 significant digits) into the test. The data are the
formula below (8 subjects x 3 planners x 2 scenes), the same in the Rust test.
"""
import math

import pandas as pd
from statsmodels.stats.anova import AnovaRM

rows = []
for s in range(8):
    for a in range(3):
        for b in range(2):
            y = 200 + 15 * a - 8 * b + 6 * a * b + 10 * math.sin(1.7 * s + a) + 4 * math.cos(2.3 * s * (b + 1)) + s + 3 * math.sin(1.1 * s * (a + 1) * (b + 2) + 0.4 * a)
            rows.append({"subject": s, "planner": a, "scene": b, "y": y})
df = pd.DataFrame(rows)
res = AnovaRM(df, "y", "subject", within=["planner", "scene"]).fit()
for name, r in res.anova_table.iterrows():
    print(name, repr(float(r["F Value"])), repr(float(r["Num DF"])), repr(float(r["Den DF"])), repr(float(r["Pr > F"])))
