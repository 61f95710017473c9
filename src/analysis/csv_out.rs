//! stats.csv: every number of stats.json as one tidy row (one statistic per row), so that R,
//! pandas or a spreadsheet can filter it without parsing JSON.

use super::compare::{Comparison, ConditionSummary, NamedT};
use super::results::Analysis;
use super::stats::{TTest, Wilcoxon};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::Path;

/// One statistic. Blank cells do not apply (e.g. `index` outside per-interaction rows).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct StatRow {
    /// per_interaction, overall, per_subject_total, paired_t, wilcoxon, rm_anova,
    /// bonferroni_t, friedman, first_vs_last, likert, slider, tlx_raw, tlx_weighted,
    /// choice_counts.
    pub section: String,
    pub environment: String,
    /// A measure column, or the Likert item.
    pub measure: String,
    pub condition: String,
    /// "A - B" for pairwise tests, "A, B, C" for omnibus tests.
    pub comparison: String,
    pub index: Option<i64>,
    pub statistic: String,
    pub value: f64,
}

struct Rows<'a> {
    rows: Vec<StatRow>,
    environment: &'a str,
    measure: &'a str,
}

impl Rows<'_> {
    fn push(
        &mut self,
        section: &str,
        condition: &str,
        comparison: &str,
        index: Option<i64>,
        stats: &[(&str, f64)],
    ) {
        for (statistic, value) in stats {
            self.rows.push(StatRow {
                section: section.to_string(),
                environment: self.environment.to_string(),
                measure: self.measure.to_string(),
                condition: condition.to_string(),
                comparison: comparison.to_string(),
                index,
                statistic: statistic.to_string(),
                value: *value,
            });
        }
    }

    fn t(&mut self, section: &str, condition: &str, comparison: &str, t: &TTest) {
        self.push(
            section,
            condition,
            comparison,
            None,
            &[
                ("t", t.t),
                ("df", t.df),
                ("p", t.p),
                ("mean_diff", t.mean_diff),
                ("se_diff", t.se_diff),
                ("n", t.n as f64),
            ],
        );
    }

    /// One condition's n, mean, sd and se.
    fn summary(&mut self, section: &str, s: &ConditionSummary) {
        let stats = [
            ("n", s.n as f64),
            ("mean", s.mean),
            ("sd", s.sd),
            ("se", s.se),
        ];
        self.push(section, &s.condition, "", None, &stats);
    }

    fn wilcoxon(&mut self, section: &str, condition: &str, comparison: &str, w: &Wilcoxon) {
        self.push(
            section,
            condition,
            comparison,
            None,
            &[
                ("V", w.v),
                ("p", w.p),
                ("n", w.n as f64),
                ("zeros", w.zeros as f64),
                ("z", w.z.unwrap_or(f64::NAN)),
                ("exact", f64::from(u8::from(w.z.is_none()))),
            ],
        );
    }

    fn named_t(&mut self, section: &str, t: &NamedT) {
        self.t(section, "", &t.comparison, &t.test);
        if let Some(p) = t.p_bonferroni {
            self.push(section, "", &t.comparison, None, &[("p_bonferroni", p)]);
        }
    }

    fn comparison(&mut self, c: &Comparison) {
        let all = c.conditions.join(", ");
        if let Some(t) = &c.paired_t {
            self.named_t("paired_t", t);
        }
        if let Some(w) = &c.wilcoxon {
            let name = c
                .paired_t
                .as_ref()
                .map_or(all.clone(), |t| t.comparison.clone());
            self.wilcoxon("wilcoxon", "", &name, w);
        }
        if let Some(a) = &c.rm_anova {
            self.push(
                "rm_anova",
                "",
                &all,
                None,
                &[
                    ("F", a.f),
                    ("df1", a.df1),
                    ("df2", a.df2),
                    ("p", a.p),
                    ("eps_gg", a.eps_gg),
                    ("df1_gg", a.df1_gg),
                    ("df2_gg", a.df2_gg),
                    ("p_gg", a.p_gg),
                    ("eps_hf", a.eps_hf),
                    ("df1_hf", a.df1_hf),
                    ("df2_hf", a.df2_hf),
                    ("p_hf", a.p_hf),
                    ("eta2_partial", a.eta2_partial),
                    ("n", a.n_subjects as f64),
                ],
            );
            if let Some(s) = &a.sphericity {
                self.push(
                    "rm_anova",
                    "",
                    &all,
                    None,
                    &[
                        ("mauchly_w", s.w),
                        ("mauchly_chi2", s.chi2),
                        ("mauchly_df", s.df),
                        ("mauchly_p", s.p),
                    ],
                );
            }
        }
        for p in &c.pairwise {
            self.named_t("bonferroni_t", p);
        }
        if let Some(f) = &c.friedman {
            self.push(
                "friedman",
                "",
                &all,
                None,
                &[
                    ("chi2", f.chi2),
                    ("df", f.df),
                    ("p", f.p),
                    ("kendall_w", f.kendall_w),
                    ("n", f.n as f64),
                ],
            );
        }
    }
}

/// Flattens the analysis into tidy rows, in the order of stats.json.
pub fn rows(a: &Analysis) -> Vec<StatRow> {
    let mut out = Vec::new();
    for env in &a.results {
        for m in &env.measures {
            let mut r = Rows {
                rows: Vec::new(),
                environment: &env.environment,
                measure: &m.measure,
            };
            for s in &m.per_interaction {
                r.push(
                    "per_interaction",
                    &s.condition,
                    "",
                    Some(s.index),
                    &[("n", s.n as f64), ("mean", s.mean), ("se", s.se)],
                );
            }
            for (section, list) in [
                ("overall", &m.overall),
                ("per_subject_total", &m.per_subject_total),
            ] {
                for s in list {
                    r.summary(section, s);
                }
            }
            r.comparison(&m.comparison);
            for d in &m.decay {
                r.push(
                    "first_vs_last",
                    &d.condition,
                    "first - last",
                    None,
                    &[
                        ("k", d.k as f64),
                        ("n", d.n_subjects as f64),
                        ("first_mean", d.first_mean),
                        ("last_mean", d.last_mean),
                    ],
                );
                if let Some(t) = &d.t {
                    r.push(
                        "first_vs_last",
                        &d.condition,
                        "first - last",
                        None,
                        &[("t", t.t), ("df", t.df), ("p", t.p)],
                    );
                }
                if let Some(w) = &d.wilcoxon {
                    r.push(
                        "first_vs_last",
                        &d.condition,
                        "first - last",
                        None,
                        &[("V", w.v), ("p_wilcoxon", w.p)],
                    );
                }
            }
            out.extend(r.rows);
        }
    }
    for item in &a.likert {
        let mut r = Rows {
            rows: Vec::new(),
            environment: "",
            measure: &item.item,
        };
        for s in &item.summary {
            r.summary("likert", s);
        }
        r.comparison(&item.comparison);
        out.extend(r.rows);
    }
    for item in &a.sliders {
        let mut r = Rows {
            rows: Vec::new(),
            environment: "",
            measure: &item.item,
        };
        for s in &item.summary {
            r.summary("slider", s);
        }
        r.comparison(&item.comparison);
        out.extend(r.rows);
    }
    for t in &a.tlx {
        let scores = [
            ("tlx_raw", Some(&t.raw)),
            ("tlx_weighted", t.weighted.as_ref()),
        ];
        for (section, score) in scores {
            let Some(score) = score else { continue };
            let mut r = Rows {
                rows: Vec::new(),
                environment: "",
                measure: &t.tlx,
            };
            for s in &score.summary {
                r.summary(section, s);
            }
            r.comparison(&score.comparison);
            out.extend(r.rows);
        }
    }
    for c in &a.choices {
        for k in &c.conditions {
            for (option, n) in &k.counts {
                out.push(StatRow {
                    section: "choice_counts".into(),
                    environment: String::new(),
                    measure: c.item.clone(),
                    condition: k.condition.clone(),
                    comparison: String::new(),
                    index: None,
                    statistic: format!("count:{option}"),
                    value: *n as f64,
                });
            }
        }
    }
    out
}

pub fn write(a: &Analysis, path: &Path) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for row in rows(a) {
        w.serialize(row)?;
    }
    w.flush()?;
    Ok(())
}
