"""Reference values for tests/analysis_stats.rs.

Run with SciPy 1.17.1, NumPy 2.4.6, pingouin 0.7.0, pandas 3.1.2 (Python 3.11.7):
    python3 tests/reference/stats_reference.py
and paste the printed numbers (repr, 17 significant digits) into the tests.
"""
import numpy as np
import pandas as pd
import pingouin as pg
import scipy.stats as st

np.set_printoptions(precision=17)


def show(name, *vals):
    print(name, ", ".join(repr(float(v)) for v in vals))


# --- paired / one-sample t ---------------------------------------------------------------
# Dataset T1: a textbook-sized paired sample.
t1x = [12.1, 14.3, 11.8, 15.0, 13.2, 12.7, 16.1, 14.8, 13.9, 12.4]
t1y = [11.0, 13.9, 12.2, 13.1, 12.0, 12.9, 14.2, 13.6, 13.1, 11.1]
r = st.ttest_rel(t1x, t1y)
show("T1 paired t df p", r.statistic, r.df, r.pvalue)
# Dataset T2: formula data, x_i = sin(i) * 3 + i / 7, y_i = cos(1.3 i) * 2 + i / 6, i = 0..40.
i = np.arange(40)
t2x = np.sin(i) * 3 + i / 7
t2y = np.cos(1.3 * i) * 2 + i / 6
r = st.ttest_rel(t2x, t2y)
show("T2 paired t df p", r.statistic, r.df, r.pvalue)
r = st.ttest_1samp(t1x, 13.0)
show("T1x one-sample mu=13 t df p", r.statistic, r.df, r.pvalue)
r = st.ttest_1samp(t2x, 2.0)
show("T2x one-sample mu=2 t df p", r.statistic, r.df, r.pvalue)


# --- Wilcoxon signed-rank, R semantics (V = sum of positive ranks) -------------------------
def v_stat(x, y):
    d = np.asarray(x, float) - np.asarray(y, float)
    d = d[d != 0]
    rk = st.rankdata(np.abs(d))
    return rk[d > 0].sum()


def wil(name, x, y, method):
    r = st.wilcoxon(x, y, zero_method="wilcox", correction=True, method=method)
    show(name + " V p", v_stat(x, y), r.pvalue)


# W1: Accord.NET issue 848 (R: V = 258, p-value = 0.0361), ties and zeros -> normal approx.
w1a = [600, 250, 550, 350, 300, 400, 300, 100, 250, 400, 200, 650, 300, 250, 550, 100, 450,
       500, 300, 250, 750, 300, 450, 450, 150, 450, 450, 200, 450, 200, 500, 500, 300, 250, 250]
w1b = [250, 300, 550, 450, 300, 300, 450, 250, 50, 400, 250, 650, 300, 200, 450, 100, 350,
       150, 300, 150, 500, 200, 450, 400, 200, 300, 350, 300, 250, 500, 450, 500, 250, 50, 50]
wil("W1 (848) approx", w1a, w1b, "approx")
# W2: R's own ?wilcox.test example (Hollander & Wolfe p. 29; R prints V = 40, p-value = 0.03906),
# no ties, no zeros, n = 9 -> exact.
w2x = [1.83, 0.50, 1.62, 2.48, 1.68, 1.88, 1.55, 3.06, 1.30]
w2y = [0.878, 0.647, 0.598, 2.05, 1.06, 1.29, 1.06, 3.14, 1.29]
wil("W2 exact", w2x, w2y, "exact")
# W3: small Likert-like sample with ties and zeros -> normal approx.
w3x = [5, 6, 4, 7, 5, 3, 6, 6, 5, 4, 7, 2, 5, 6]
w3y = [4, 6, 2, 5, 5, 4, 3, 5, 3, 4, 4, 2, 6, 3]
wil("W3 ties+zeros approx", w3x, w3y, "approx")
# W4: n = 60 untied differences (n >= 50 -> normal approx), d_i = sin(2.1 i + 0.3) + 0.15.
j = np.arange(60)
w4 = np.sin(2.1 * j + 0.3) + 0.15
wil("W4 n=60 approx", w4, np.zeros(60), "approx")
# W5: exact, n = 20, d_i = cos(1.7 i) - 0.2 (untied).
j = np.arange(20)
w5 = np.cos(1.7 * j) - 0.2
wil("W5 n=20 exact", w5, np.zeros(20), "exact")


# --- one-way repeated-measures ANOVA ------------------------------------------------------
def rm(name, wide):
    n, k = wide.shape
    df = pd.DataFrame(wide, columns=[f"c{j}" for j in range(k)])
    df["s"] = range(n)
    long = df.melt(id_vars="s", var_name="cond", value_name="y")
    a = pg.rm_anova(long, dv="y", within="cond", subject="s", correction=True, detailed=True)
    row = a.iloc[0]
    eps_gg = pg.epsilon(long, dv="y", within="cond", subject="s", correction="gg")
    eps_hf = pg.epsilon(long, dv="y", within="cond", subject="s", correction="hf")
    df1, df2 = row["DF"], a.iloc[1]["DF"]
    show(name + " F df1 df2 p", row["F"], df1, df2, row["p_unc"] if "p_unc" in row else row["p-unc"])
    show(name + " eps_gg eps_hf (table eps, p_GG_corr)", eps_gg, eps_hf, row.get("eps", np.nan), row.get("p_GG_corr", np.nan))
    pgg = st.f.sf(row["F"], df1 * eps_gg, df2 * eps_gg)
    phf = st.f.sf(row["F"], df1 * eps_hf, df2 * eps_hf)
    show(name + " df1_gg df2_gg p_gg p_hf", df1 * eps_gg, df2 * eps_gg, pgg, phf)
    spher, W, chi2, ddof, pval = pg.sphericity(long, dv="y", within="cond", subject="s")
    show(name + " mauchly W chi2 df p", W, chi2, ddof, pval)
    pw = pg.pairwise_tests(long, dv="y", within="cond", subject="s", padjust="bonf")
    for _, p in pw.iterrows():
        show(name + f" pair {p['A']}-{p['B']} t p p_bonf", p["T"], p["p_unc"] if "p_unc" in p else p["p-unc"],
             p["p_corr"] if "p_corr" in p else p["p-corr"])
    print(a.columns.tolist())


# R1: pingouin's own docstring example (W = 0.210, GG 0.56, HF 0.62).
r1 = np.array([[2.2, 1.1, 8.2], [3.1, 2.5, 4.5], [4.3, 4.1, 3.4], [4.1, 5.2, 6.2], [7.2, 6.4, 7.2]])
rm("R1", r1)
# R2: 12 subjects x 4 conditions, y_ij = 10 + 2 sin(3.1 i) + j * (0.4 + 0.3 cos(i)) + 0.8 sin(i*j + 1).
ii, jj = np.meshgrid(np.arange(12), np.arange(4), indexing="ij")
r2 = 10 + 2 * np.sin(3.1 * ii) + jj * (0.4 + 0.3 * np.cos(ii)) + 0.8 * np.sin(ii * jj + 1)
rm("R2", r2)


# --- Friedman -----------------------------------------------------------------------------
f1 = np.array([[5, 4, 6], [3, 3, 5], [6, 5, 7], [4, 2, 6], [5, 5, 5], [2, 3, 6], [4, 3, 7],
               [6, 4, 5]], float)
r = st.friedmanchisquare(*f1.T)
show("F1 chi2 p", r.statistic, r.pvalue)
ii, jj = np.meshgrid(np.arange(15), np.arange(4), indexing="ij")
f2 = np.round(4 + 2 * np.sin(1.9 * ii + jj) + 0.5 * jj)
r = st.friedmanchisquare(*f2.T)
show("F2 chi2 p", r.statistic, r.pvalue)
print(f2.tolist())

# --- first vs last (k = 2) on R2's rows read as series -------------------------------------
series = r2  # 12 subjects x 4 interactions
first = series[:, :2].mean(axis=1)
last = series[:, 2:].mean(axis=1)
r = st.ttest_rel(first, last)
show("D1 first-last k=2 t df p", r.statistic, r.df, r.pvalue)
first = r1[:, 0]
last = r1[:, 2]
r = st.ttest_rel(first, last)
show("D2 first-last k=1 (R1 rows) t df p", r.statistic, r.df, r.pvalue)
