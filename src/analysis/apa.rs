//! Statistics written the way a paper reports them (APA style): "t(99) = -10.73, p < .001",
//! "F(1.85, 35.1) = 12.3, p = .003", "V = 258, p = .036", "chi2(2) = 7.60, p = .022", and a
//! comparison as the rows of report.md's tables ([`comparison_rows`]).

use super::compare::Comparison;
use super::stats::{Friedman, RmAnova, TTest, Wilcoxon};
use std::fmt::Write;

/// "p < .001" below .001, otherwise "p = .036" (three decimals, no leading zero).
pub fn format_p(p: f64) -> String {
    if p.is_nan() {
        // Not 1.000: an undefined test has no p (min(1.0) would turn NaN into 1).
        "p undefined".to_string()
    } else if p < 0.001 {
        "p < .001".to_string()
    } else {
        format!("p = {}", strip_leading_zero(&format!("{:.3}", p.min(1.0))))
    }
}

/// A degree of freedom: an integer when it is one, otherwise three significant figures
/// (corrected df such as 1.85 or 35.1).
pub fn format_df(df: f64) -> String {
    if (df - df.round()).abs() < 1e-9 {
        format!("{}", df.round() as i64)
    } else {
        significant(df, 3)
    }
}

/// "t(99) = -10.73, p < .001".
pub fn format_t(t: &TTest) -> String {
    format!("t({}) = {:.2}, {}", format_df(t.df), t.t, format_p(t.p))
}

/// "V = 258, p = .036" (V is an integer or ends in .5 with ties), with the zero differences
/// the test dropped, if any: "V = 12, p = .250 (3 zero differences dropped)".
pub fn format_wilcoxon(w: &Wilcoxon) -> String {
    let v = if w.v.fract() == 0.0 {
        format!("{}", w.v as i64)
    } else {
        format!("{:.1}", w.v)
    };
    let dropped = match w.zeros {
        0 => String::new(),
        1 => " (1 zero difference dropped)".to_string(),
        z => format!(" ({z} zero differences dropped)"),
    };
    format!("V = {v}, {}{dropped}", format_p(w.p))
}

/// "F(2, 38) = 12.30, p < .001" with the uncorrected degrees of freedom.
pub fn format_f(f: f64, df1: f64, df2: f64, p: f64) -> String {
    if !f.is_finite() {
        return format!(
            "F({}, {}) not computed (no variance left in its error term)",
            format_df(df1),
            format_df(df2)
        );
    }
    format!(
        "F({}, {}) = {}, {}",
        format_df(df1),
        format_df(df2),
        format_stat(f),
        format_p(p)
    )
}

/// The RM-ANOVA line: Greenhouse-Geisser-corrected when Mauchly's test rejects sphericity
/// (p < .05), as is the convention; otherwise uncorrected.
pub fn format_rm_anova(a: &RmAnova) -> String {
    match a.sphericity {
        Some(s) if s.p < 0.05 => format_f(a.f, a.df1_gg, a.df2_gg, a.p_gg),
        _ => format_f(a.f, a.df1, a.df2, a.p),
    }
}

/// "χ²(2) = 7.60, p = .022".
pub fn format_friedman(f: &Friedman) -> String {
    format!("χ²({}) = {:.2}, {}", format_df(f.df), f.chi2, format_p(f.p))
}

/// Mauchly's test: "W = 0.210, p = .096".
pub fn format_mauchly(w: f64, p: f64) -> String {
    format!("W = {w:.3}, {}", format_p(p))
}

/// "12.3 ± 0.45": a mean and its standard error.
pub fn format_mean_se(mean: f64, se: f64) -> String {
    if se.is_finite() {
        format!("{} ± {}", format_stat(mean), format_stat(se))
    } else {
        format_stat(mean)
    }
}

/// A test statistic or a descriptive value: three significant figures, at least one decimal
/// below 1000 ("12.3", "97.7", "8.60", "0.0452").
pub fn format_stat(x: f64) -> String {
    if !x.is_finite() {
        return "NA".into();
    }
    if x.abs() >= 1000.0 {
        return format!("{x:.0}");
    }
    significant(x, 3)
}

fn significant(x: f64, digits: i32) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (digits - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

fn strip_leading_zero(s: &str) -> String {
    s.strip_prefix("0.")
        .map(|r| format!(".{r}"))
        .or_else(|| s.strip_prefix("-0.").map(|r| format!("-.{r}")))
        .unwrap_or_else(|| s.to_string())
}

/// Every test of `c` as rows `| label | test | result |`, and why any was not computed.
pub fn comparison_rows(s: &mut String, label: &str, c: &Comparison) {
    let n = c.n_subjects;
    if let Some(t) = &c.paired_t {
        let _ = writeln!(
            s,
            "| {label} | Paired t ({}), n = {n} | {} |",
            t.comparison.replace(" - ", " − "),
            format_t(&t.test)
        );
    }
    if let Some(w) = &c.wilcoxon {
        let _ = writeln!(
            s,
            "| {label} | Wilcoxon signed-rank | {} |",
            format_wilcoxon(w)
        );
    }
    if let Some(a) = &c.rm_anova {
        let _ = writeln!(
            s,
            "| {label} | RM-ANOVA ({}), n = {n} | {} |",
            c.conditions.join(", "),
            format_rm_anova(a)
        );
        if let Some(sp) = &a.sphericity {
            let _ = writeln!(
                s,
                "| {label} | Mauchly's test; GG ε, HF ε | {}; ε = {:.3}, {} (GG: {}) |",
                format_mauchly(sp.w, sp.p),
                a.eps_gg,
                if a.eps_hf.is_finite() {
                    format!("{:.3}", a.eps_hf)
                } else {
                    "not computed (too few subjects)".into()
                },
                format_f(a.f, a.df1_gg, a.df2_gg, a.p_gg)
            );
        }
    }
    for p in &c.pairwise {
        let _ = writeln!(
            s,
            "| {label} | Bonferroni post hoc: {} | t({}) = {:.2}, {} (Bonferroni; uncorrected {}) |",
            p.comparison.replace(" - ", " − "),
            format_df(p.test.df),
            p.test.t,
            format_p(p.p_bonferroni.unwrap_or(f64::NAN)),
            format_p(p.test.p)
        );
    }
    if let Some(f) = &c.friedman {
        let _ = writeln!(s, "| {label} | Friedman | {} |", format_friedman(f));
    }
    for note in &c.notes {
        let _ = writeln!(s, "| {label} | (not computed) | {note} |");
    }
}
