//! `analyze --power`: the observed effect of every comparison in a pilot and the participants a
//! study needs to detect it with 80% and 90% power (two-sided, alpha = .05).
//!
//! Effects are the pilot's own, so they carry its sampling error (and small pilots overstate
//! effects on average): the numbers say what the pilot implies, not what the study will find.
//! The formulas are in [`stats::power`](super::stats::power).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context as _, Result};

use super::compare::{Comparison, NamedT};
use super::results::Analysis;
pub use super::results::PowerRow;
use super::stats::power::{PowerPlan, cohens_f, paired_t_power, plan, rm_anova_power};

/// The study's significance level; post hoc pairs divide it by their number (Bonferroni), as
/// the report's tests do.
pub const ALPHA: f64 = 0.05;

/// Who took part and the counterbalancing cycle, as every row repeats them.
#[derive(Debug, Clone)]
struct Pilot {
    who: String,
    simulated: bool,
    orders: usize,
}

/// Plans for every comparison the analysis could compute. When any participant was simulated,
/// the rows of answers a simulated participant makes up (Likert, sliders, TLX: seeded draws,
/// docs/humans.md) are withheld: their effects are of the generator, not of anyone's opinion.
pub fn plans(a: &Analysis) -> Vec<PowerRow> {
    let pilot = Pilot {
        who: a.sources.participants(),
        simulated: a.sources.any_simulated(),
        orders: a.sources.orders(),
    };
    let mut out = Vec::new();
    for env in &a.results {
        for m in &env.measures {
            comparison_plans(
                &mut out,
                &pilot,
                &env.environment,
                &m.measure,
                &m.comparison,
            );
        }
    }
    if pilot.simulated {
        return out;
    }
    for item in &a.likert {
        let measure = format!("likert:{}", item.item);
        comparison_plans(&mut out, &pilot, "", &measure, &item.comparison);
    }
    for t in &a.tlx {
        let measure = format!("tlx:{}:raw", t.tlx);
        comparison_plans(&mut out, &pilot, "", &measure, &t.raw.comparison);
        if let Some(w) = &t.weighted {
            let measure = format!("tlx:{}:weighted", t.tlx);
            comparison_plans(&mut out, &pilot, "", &measure, &w.comparison);
        }
    }
    out
}

fn comparison_plans(
    out: &mut Vec<PowerRow>,
    pilot: &Pilot,
    environment: &str,
    measure: &str,
    c: &Comparison,
) {
    let cycles = |n: Option<usize>| n.map(|n| n.div_ceil(pilot.orders) * pilot.orders);
    let row = |test: &str, comparison: String, effect, p: PowerPlan| PowerRow {
        environment: environment.to_string(),
        measure: measure.to_string(),
        test: test.to_string(),
        comparison,
        effect,
        effect_size: p.effect_size,
        alpha: p.alpha,
        n_pilot: p.n_pilot,
        power_at_pilot_n: p.power_at_pilot_n,
        n_for_80: p.n_for_80,
        n_for_90: p.n_for_90,
        orders: pilot.orders,
        n_for_80_balanced: cycles(p.n_for_80),
        n_for_90_balanced: cycles(p.n_for_90),
        pilot: pilot.who.clone(),
    };
    if let Some(t) = &c.paired_t {
        out.push(row(
            "paired t",
            t.comparison.clone(),
            "d_z",
            paired(t, ALPHA),
        ));
    }
    if let Some(anova) = &c.rm_anova {
        let (n, k) = (anova.n_subjects, anova.k_conditions);
        let f = cohens_f(anova.ss_condition, anova.ss_error, n, k);
        let p = plan(f, n, ALPHA, |m| rm_anova_power(f, k, m, ALPHA));
        out.push(row("RM-ANOVA", c.conditions.join(", "), "f", p));
    }
    let alpha = ALPHA / c.pairwise.len().max(1) as f64;
    for t in &c.pairwise {
        let p = paired(t, alpha);
        out.push(row(
            "pairwise t (Bonferroni)",
            t.comparison.clone(),
            "d_z",
            p,
        ));
    }
}

/// d_z = mean(x - y) / sd(x - y) = t / sqrt(n).
fn paired(t: &NamedT, alpha: f64) -> PowerPlan {
    let d_z = t.test.t / (t.test.n as f64).sqrt();
    plan(d_z, t.test.n, alpha, |m| paired_t_power(d_z, m, alpha))
}

/// power.csv: one tidy row per comparison (blank n where no n up to the search's limit reaches
/// the power, or the effect is zero).
pub fn write_csv(rows: &[PowerRow], path: &Path) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The report's section: a table per measure.
pub fn markdown(s: &mut String, rows: &[PowerRow], a: &Analysis) {
    let _ = writeln!(
        s,
        "## Power from this pilot\n\nThe effect each comparison shows in these data, and the \
         participants a study needs to detect it with 80% and 90% power (two-sided, alpha = .05; \
         post hoc pairs at .05 divided by their number). Paired tests: Cohen's d_z; RM-ANOVA: \
         Cohen's f over the error variance, sphericity assumed. A pilot's effect carries its own \
         sampling error, and small pilots overstate effects on average. \"balanced\" rounds n up \
         to a whole number of counterbalancing cycles ({}).\n",
        match a.sources.crossed() {
            false => format!("{} condition orders", a.sources.orders()),
            true => format!(
                "{} participant orders: the condition orders crossed with the block orders",
                a.sources.orders()
            ),
        }
    );
    if a.sources.any_simulated() {
        let _ = writeln!(
            s,
            "**These participants were {}.** Every effect below is the simulator's: \
             a simulated driver repeats its rule with little noise, so its effects are far \
             larger than people's and the n far smaller than a study of people needs. Rows for \
             answers a simulated participant makes up (Likert items, sliders, the TLX) are \
             withheld. Use these rows to check a design runs, not to size a study.\n",
            a.sources.participants()
        );
    }
    if rows.is_empty() {
        let _ = writeln!(
            s,
            "No comparison could be computed (each needs at least two subjects with every \
             condition).\n"
        );
        return;
    }
    let _ = writeln!(
        s,
        "| environment | measure | test | comparison | effect | pilot | pilot n | power at pilot n | n for 80% (balanced) | n for 90% (balanced) |\n|---|---|---|---|---|---|---|---|---|---|"
    );
    let n = |x: Option<usize>| x.map_or_else(|| "-".to_string(), |n| n.to_string());
    for r in rows {
        let measure = match (
            r.measure.strip_prefix("likert:"),
            r.measure.strip_prefix("tlx:"),
        ) {
            (Some(item), _) => format!("Likert: {}", a.display.item(item)),
            (_, Some(tlx)) => format!("NASA-TLX {}", tlx.replace(':', ", ")),
            _ => super::table::measure_label(&r.measure).to_string(),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} = {:.2} | {} | {} | {:.2} | {} ({}) | {} ({}) |",
            r.environment,
            measure,
            r.test,
            r.comparison,
            r.effect,
            r.effect_size,
            r.pilot,
            r.n_pilot,
            r.power_at_pilot_n,
            n(r.n_for_80),
            n(r.n_for_80_balanced),
            n(r.n_for_90),
            n(r.n_for_90_balanced),
        );
    }
    let _ = writeln!(
        s,
        "\n\"-\": a zero effect, or more than {} participants.\n",
        super::stats::power::MAX_N
    );
}
