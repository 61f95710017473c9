//! report.md: the analysis written the way a paper reports it, section by section (the
//! statistics' strings are [`super::apa`]'s).

use super::apa::{
    comparison_rows, format_f, format_mean_se, format_stat, format_t, format_wilcoxon,
};
use super::compare::MIN_SUBJECTS;
use super::results::{Analysis, EnvironmentResult, LikertTest};
use super::table::SourceKind;
use std::collections::BTreeSet;
use std::fmt::Write;

/// The Markdown report: tables written the way a paper reports them.
pub fn markdown(a: &Analysis) -> String {
    let mut s = String::new();
    let source = match a.kind {
        SourceKind::Study => "study sessions",
        SourceKind::Simulation => "a `simulate` run",
    };
    let _ = writeln!(s, "# Analysis of `{}`\n", a.data_dir);
    let _ = writeln!(
        s,
        "Data from {source}: {} subjects, {} observations ({} rows left out: aborted or \
         interrupted trials, blank answers), {} file(s).  \nConditions: {}. Environments: {}.\n",
        a.subjects.len(),
        a.n_observations,
        a.skipped_rows,
        a.files.len(),
        a.conditions
            .iter()
            .map(|c| a.display.condition(c))
            .collect::<Vec<_>>()
            .join(", "),
        a.environments.join(", ")
    );
    if a.kind == SourceKind::Study {
        sources_section(&mut s, &a.sources);
    }
    if !a.missing_values.is_empty() {
        let list: Vec<String> = a
            .missing_values
            .iter()
            .map(|(m, n)| format!("{} {n}", super::table::measure_label(m)))
            .collect();
        let _ = writeln!(
            s,
            "**Missing values** (a blank cell in a completed row, left out of that measure's \
             means and tests): {}.\n",
            list.join(", ")
        );
    }
    if !a.bad_rows.is_empty() {
        let _ = writeln!(
            s,
            "**{} bad rows were left out** (`--skip-bad-rows`):\n",
            a.bad_rows.len()
        );
        for b in &a.bad_rows {
            let _ = writeln!(s, "- `{}` line {}: {}", b.file, b.line, b.reason);
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "Values are means ± standard errors across subjects of each subject's mean over all \
         interactions. Paired tests use one value per subject and condition. With two conditions \
         we report paired t-tests and Wilcoxon signed-rank tests (V = sum of positive ranks of \
         the first minus the second condition); with three or more a one-way repeated-measures \
         ANOVA (Greenhouse-Geisser corrected when Mauchly's test gives p < .05) and \
         Bonferroni-corrected pairwise paired t-tests.\n"
    );
    if !a.demographics.is_empty() {
        participants_section(&mut s, a);
    }
    for env in &a.results {
        environment_section(&mut s, env, a.decay_k);
    }
    design_sections(&mut s, a);
    if !a.likert.is_empty() {
        likert_section(&mut s, a);
    }
    super::report_questions::sections(&mut s, a);
    if !a.belief_entropy.is_empty() {
        belief_section(&mut s, a);
    }
    if let Some(rows) = &a.power {
        super::power::markdown(&mut s, rows, a);
    }
    if !a.plots.is_empty() {
        let _ = writeln!(s, "## Figures\n");
        for p in &a.plots {
            let _ = writeln!(s, "![{p}]({p})\n");
        }
    }
    s
}

/// The robot's belief: its entropy after the first and the last trial of each condition's
/// blocks (the plots show every trial, and each participant's P(phi)).
fn belief_section(s: &mut String, a: &Analysis) {
    let _ = writeln!(
        s,
        "## The robot's belief\n\nEntropy of the belief at the end of a trial, in bits (0: \
         certain; log2 of the number of values: uniform), mean ± s.e. over participants, from \
         beliefs.csv.\n\n| condition | variable | after trial | n | entropy (bits) |\n|---|---|---|---|---|"
    );
    let mut keys: Vec<(&str, &str)> = a
        .belief_entropy
        .iter()
        .map(|e| (e.condition.as_str(), e.variable.as_str()))
        .collect();
    keys.dedup();
    for (c, v) in keys {
        let of: Vec<_> = a
            .belief_entropy
            .iter()
            .filter(|e| e.condition == c && e.variable == v)
            .collect();
        let ends = [of.first(), of.last()];
        for e in ends.iter().flatten().take(if of.len() > 1 { 2 } else { 1 }) {
            let _ = writeln!(
                s,
                "| {c} | {v} | {} | {} | {:.3} ± {:.3} |",
                e.trial_in_block, e.n, e.mean_bits, e.se_bits
            );
        }
    }
    let _ = writeln!(s);
}

/// The demographics form: numbers as mean ± s.d., choices as counts.
fn participants_section(s: &mut String, a: &Analysis) {
    let _ = writeln!(
        s,
        "## Participants

| Field | n | Answers |
|---|---|---|"
    );
    for d in &a.demographics {
        let answers = match (d.mean, d.sd) {
            (Some(m), Some(sd)) => format!("{m:.1} ± {sd:.1} (mean ± s.d.)"),
            (Some(m), None) => format!("{m:.1}"),
            _ => d
                .counts
                .iter()
                .map(|(v, n)| format!("{v}: {n}"))
                .collect::<Vec<_>>()
                .join(", "),
        };
        let _ = writeln!(s, "| {} | {} | {answers} |", d.item, d.n);
    }
    let _ = writeln!(s);
}

fn environment_section(s: &mut String, env: &EnvironmentResult, k: usize) {
    let title = if env.pooled {
        "All environments (averaged)".to_string()
    } else {
        format!("Environment: {}", env.environment)
    };
    let _ = writeln!(s, "## {title}\n");
    let conditions: Vec<String> = env
        .measures
        .iter()
        .flat_map(|m| m.overall.iter().map(|c| c.condition.clone()))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let _ = writeln!(s, "| Measure | {} |", conditions.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(conditions.len()));
    for m in &env.measures {
        let cells: Vec<String> = conditions
            .iter()
            .map(|c| {
                m.overall
                    .iter()
                    .find(|o| &o.condition == c)
                    .map_or("–".to_string(), |o| format_mean_se(o.mean, o.se))
            })
            .collect();
        let _ = writeln!(s, "| {} | {} |", m.label, cells.join(" | "));
        if m.measure == "success" {
            // Simulation 2 reports successes as counts per subject.
            let cells: Vec<String> = conditions
                .iter()
                .map(|c| {
                    m.per_subject_total
                        .iter()
                        .find(|o| &o.condition == c)
                        .map_or("–".to_string(), |o| format_mean_se(o.mean, o.se))
                })
                .collect();
            let _ = writeln!(s, "| Success count per subject | {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(s, "\n**Condition comparisons**\n");
    let _ = writeln!(s, "| Measure | Test | Result |\n|---|---|---|");
    for m in &env.measures {
        comparison_rows(s, &m.label, &m.comparison);
    }
    let _ = writeln!(
        s,
        "\n**Influence decay: first {k} vs last {k} interaction(s)** (paired t of first - last; \
         a negative t means the measure grew)\n"
    );
    let _ = writeln!(
        s,
        "| Measure | Condition | First | Last | Paired t | Wilcoxon |\n|---|---|---|---|---|---|"
    );
    for m in &env.measures {
        for d in &m.decay {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                m.label,
                d.condition,
                format_stat(d.first_mean),
                format_stat(d.last_mean),
                d.t.as_ref().map_or_else(|| missing(d.n_subjects), format_t),
                d.wilcoxon
                    .as_ref()
                    .map_or_else(|| missing(d.n_subjects), format_wilcoxon),
            );
        }
    }
    let _ = writeln!(s);
}

/// What a decay cell says without its test: too few subjects, or (the notes say) no variance.
fn missing(n: usize) -> String {
    if n < MIN_SUBJECTS {
        format!("not computed (n = {n})")
    } else {
        "–".to_string()
    }
}

fn likert_section(s: &mut String, a: &Analysis) {
    let test = match a.likert_test {
        LikertTest::Friedman => "Friedman tests",
        LikertTest::RmAnova => "repeated-measures ANOVAs",
        LikertTest::Both => "Friedman tests and repeated-measures ANOVAs",
    };
    let top = a
        .likert
        .iter()
        .map(|i| a.display.scale(&i.item))
        .max()
        .unwrap_or(7);
    let _ = writeln!(
        s,
        "## Likert items (1-{top})\n\nMean ± s.e. across participants; {test} across conditions.\n"
    );
    if a.likert_off_scale > 0 {
        let n = a.likert_off_scale;
        let what = if n == 1 {
            "response lies"
        } else {
            "responses lie"
        };
        let _ = writeln!(
            s,
            "**{n} {what} outside its item's scale** and is drawn clipped at the axis (the means \
             and tests include it): check surveys.csv.\n"
        );
    }
    let conditions: Vec<String> = a
        .likert
        .iter()
        .flat_map(|i| i.summary.iter().map(|c| c.condition.clone()))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    let shown: Vec<&str> = conditions.iter().map(|c| a.display.condition(c)).collect();
    let _ = writeln!(s, "| Item | {} |", shown.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(conditions.len()));
    for item in &a.likert {
        let cells: Vec<String> = conditions
            .iter()
            .map(|c| {
                item.summary
                    .iter()
                    .find(|o| &o.condition == c)
                    .map_or("–".to_string(), |o| format_mean_se(o.mean, o.se))
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} |",
            a.display.item(&item.item),
            cells.join(" | ")
        );
    }
    let _ = writeln!(s, "\n| Item | Test | Result |\n|---|---|---|");
    for item in &a.likert {
        comparison_rows(s, &item.item, &item.comparison);
    }
    let _ = writeln!(s);
}

/// What was analysed: studies and protocol versions, participants and sessions, who took part
/// (people or simulated humans), planners that replaced the protocol's, and who was left out.
fn sources_section(s: &mut String, src: &super::sources::Sources) {
    let _ = writeln!(s, "## What was analysed\n");
    for (study, hashes) in src.studies() {
        let hashes: Vec<String> = hashes.iter().map(|h| format!("`{h}`")).collect();
        let name = if study.is_empty() {
            "(no manifest)"
        } else {
            study
        };
        let _ = writeln!(s, "- Study `{name}`, protocol sha256 {}", hashes.join(", "));
    }
    let people: BTreeSet<(&str, &str)> = src
        .sessions
        .iter()
        .map(|x| (x.study.as_str(), x.participant.as_str()))
        .collect();
    let _ = writeln!(
        s,
        "- {} participants, {} sessions{}",
        people.len(),
        src.sessions.len(),
        if src.pooled {
            " (`--pool`: studies, versions and repeated sessions pooled)"
        } else {
            ""
        }
    );
    let simulated: BTreeSet<&str> = src
        .sessions
        .iter()
        .filter_map(|x| x.simulated_human.as_deref())
        .collect();
    let n_sim = src
        .sessions
        .iter()
        .filter(|x| x.simulated_human.is_some())
        .count();
    let who = match n_sim {
        0 => "people (no session was run by a simulated human)".to_string(),
        n if n == src.sessions.len() => format!(
            "**simulated participants only** (`headless --human {}`): every number below comes \
             from the simulator, not from people",
            simulated.into_iter().collect::<Vec<_>>().join(", ")
        ),
        n => format!(
            "**{n} of {} sessions by simulated participants**",
            src.sessions.len()
        ),
    };
    let _ = writeln!(s, "- Participants: {who}");
    if let Some(note) = balance_note(src) {
        let _ = writeln!(s, "{note}");
    }
    let overrides: BTreeSet<&str> = src
        .sessions
        .iter()
        .filter_map(|x| x.planner_override.as_deref())
        .collect();
    let total = src.sessions.len();
    for p in overrides {
        let n = src
            .sessions
            .iter()
            .filter(|x| x.planner_override.as_deref() == Some(p))
            .count();
        let whose = if n == total {
            "every session".to_string()
        } else {
            format!("{n} of the {total} sessions (the others ran the protocol's planners)")
        };
        let _ = writeln!(
            s,
            "- **Planner `{p}` replaced the protocol's in every block of {whose}** (`--planner`): \
             in those sessions the conditions are the protocol's names for what ran as one \
             planner, so they differ only in name and order"
        );
    }
    if src.excluded.is_empty() {
        let _ = writeln!(s, "- Left out: none");
    } else {
        let screened = src
            .excluded
            .iter()
            .filter(|e| e.reason.starts_with("screened out"))
            .count();
        let screened = match screened {
            0 => String::new(),
            n => format!("; {n} screened out"),
        };
        let _ = writeln!(s, "- Left out ({}{screened}):", src.excluded.len());
        for e in &src.excluded {
            let who = if e.participant.is_empty() {
                "?"
            } else {
                &e.participant
            };
            let _ = writeln!(s, "  - {who}, session {}: {}", e.session, e.reason);
        }
    }
    if !src.flagged.is_empty() {
        let _ = writeln!(
            s,
            "- Kept, with a note on their screening ({}):",
            src.flagged.len()
        );
        for e in &src.flagged {
            let _ = writeln!(
                s,
                "  - {}, session {}: {}",
                e.participant, e.session, e.reason
            );
        }
    }
    let _ = writeln!(s);
}

/// The crossed design's two-way ANOVA and the order check ([`super::design`]).
fn design_sections(s: &mut String, a: &Analysis) {
    if !a.two_way.is_empty() {
        let _ = writeln!(
            s,
            "## Conditions x environments (two-way repeated-measures ANOVA)\n\nEach subject's \
             mean per condition and environment; sphericity assumed (as statsmodels' `AnovaRM`). \
             Subjects missing a cell are left out.\n\n| measure | effect | test | partial η² |\n\
             |---|---|---|---|"
        );
        for r in &a.two_way {
            let label = super::table::measure_label(&r.measure);
            match &r.test {
                Some(t) => {
                    for (name, e) in [
                        ("condition", t.a),
                        ("environment", t.b),
                        ("condition x environment", t.ab),
                    ] {
                        let eta = if e.eta2_partial.is_finite() {
                            format!("{:.3}", e.eta2_partial)
                        } else {
                            "NA".into()
                        };
                        let _ = writeln!(
                            s,
                            "| {label} | {name} (n = {}) | {} | {eta} |",
                            r.n_subjects,
                            format_f(e.f, e.df1, e.df2, e.p),
                        );
                    }
                }
                None => {
                    let _ = writeln!(s, "| {label} | (not computed) | {} | |", r.notes.join("; "));
                }
            }
            if !r.left_out.is_empty() {
                let _ = writeln!(
                    s,
                    "| {label} | left out (a cell missing) | {} | |",
                    r.left_out.join(", ")
                );
            }
        }
        let _ = writeln!(s);
    }
    if !a.order.is_empty() {
        let _ = writeln!(
            s,
            "## Order check (condition_position)\n\nThe same measures by the position each \
             condition came in, whatever the condition: a difference here is an order effect \
             (practice, fatigue), which counterbalancing spreads over the conditions.\n\n| measure \
             | test | result |\n|---|---|---|"
        );
        for o in &a.order {
            comparison_rows(s, super::table::measure_label(&o.measure), &o.comparison);
        }
        let _ = writeln!(s);
    }
    if !a.block_order.is_empty() {
        let _ = writeln!(
            s,
            "## Order check (block_position)\n\nThe same measures by the position each block \
             came in its condition, whatever its environment: a difference here is an order effect \
             within conditions, which counterbalancing the blocks spreads over the environments.\n\n\
             | measure | test | result |\n|---|---|---|"
        );
        for o in &a.block_order {
            comparison_rows(s, super::table::measure_label(&o.measure), &o.comparison);
        }
        let _ = writeln!(s);
    }
}

/// A line when the sessions are not a whole number of counterbalancing cycles: how often each
/// participant order ran (manifest condition and block orders), so that a reader sees which
/// orders the data over-represent. None when balanced, or when nothing is counterbalanced.
fn balance_note(src: &super::sources::Sources) -> Option<String> {
    let cycle = src.orders();
    let n = src.sessions.len();
    if cycle <= 1 || n.is_multiple_of(cycle) || src.studies().len() > 1 {
        return None;
    }
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for s in &src.sessions {
        let m = crate::study::log::read_manifest(std::path::Path::new(&s.dir)).ok()?;
        let blocks: Vec<String> = m.block_order.iter().map(|b| b.join(" > ")).collect();
        // The cycle balances the condition order, and with crossing the block orders too.
        let order = match m.resolved.counterbalance.crossed {
            false => m.condition_order.join(" > "),
            true => format!("{} ({})", m.condition_order.join(" > "), blocks.join("; ")),
        };
        *counts.entry(order).or_default() += 1;
    }
    let ran: Vec<String> = counts.iter().map(|(o, k)| format!("{o}: {k}")).collect();
    let balanced = match n / cycle {
        0 => format!("{cycle} sessions would be"),
        k => format!("{} or {} would be", k * cycle, (k + 1) * cycle),
    };
    Some(format!(
        "- **Not balanced**: {n} sessions are not a whole number of counterbalancing cycles \
         ({cycle} orders; {balanced}): {} of the {cycle} orders ran, {}",
        counts.len(),
        ran.join(", ")
    ))
}
