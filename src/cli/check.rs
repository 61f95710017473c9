//! `influence-sim check PROTOCOL`: validate a protocol and show what it will do, writing nothing.

use crate::study::counterbalance::balanced_latin_square;
use crate::study::preview::{Preview, preview};
use crate::study::protocol;
use clap::Args;
use std::fmt::Write;
use std::path::PathBuf;

#[derive(Args, Debug, Clone)]
pub struct CheckArgs {
    /// The protocol (TOML) to check.
    pub protocol: PathBuf,
    /// Show the orders of participants P01..PN and the balance at N (default: one row of the
    /// condition order's Latin square per participant, at least 1).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    pub participants: Option<u32>,
    /// Print the preview as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Validates; prints the timeline, the estimate, the orders and their balance. Exits 1 on an
/// invalid protocol, with the error's line and fix.
pub fn run(args: &CheckArgs) -> anyhow::Result<()> {
    let study = protocol::load(&args.protocol)?;
    let n = args.participants.map_or_else(
        || balanced_latin_square(study.conditions.len()).len().max(1),
        |n| n as usize,
    );
    let p = preview(&study, n).map_err(anyhow::Error::msg)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&p)?);
    } else {
        print!("{}", text(&p, &args.protocol.display().to_string()));
    }
    Ok(())
}

fn clock(s: f64) -> String {
    let s = s.round() as u64;
    format!("{}:{:02}", s / 60, s % 60)
}

/// The preview as a researcher reads it.
pub fn text(p: &Preview, file: &str) -> String {
    let mut o = String::new();
    let e = &p.estimate;
    let _ = writeln!(
        o,
        "{file}: valid (study '{}'); nothing was written.\n",
        p.study
    );
    let _ = writeln!(o, "Timeline of participant {}:", p.orders[0].participant);
    let _ = writeln!(o, "  {:>7}  {:>7}  what", "starts", "lasts");
    let mut at = 0.0;
    for line in &p.timeline {
        let what = if line.count > 1 {
            format!("{}: {} of them", line.what, line.count)
        } else {
            line.what.clone()
        };
        let _ = writeln!(o, "  {:>7}  {:>7}  {what}", clock(at), clock(line.seconds));
        at += line.seconds;
    }
    let _ = writeln!(
        o,
        "\nEstimated length: about {:.0} min ({} recorded trials, {} practice drives; {:.0} min of \
         driving at most). It assumes that:",
        e.total_s / 60.0,
        e.recorded_trials,
        e.practice_trials,
        e.driving_s / 60.0
    );
    for a in &p.assumptions {
        let _ = writeln!(o, "  - {a}");
    }
    let _ = writeln!(o, "\nOrders of participants 1..{}:", p.participants);
    for po in &p.orders {
        let n_rows = balanced_latin_square(po.conditions.len()).len();
        let row = po
            .square_row
            .map_or(String::new(), |r| format!(" (square row {r} of {n_rows})"));
        let blocks: Vec<String> = po
            .conditions
            .iter()
            .zip(&po.blocks)
            .map(|(c, bs)| format!("{c}: {}", bs.join(" > ")))
            .collect();
        let _ = writeln!(
            o,
            "  {}{row}: {}  |  {}",
            po.participant,
            po.conditions.join(" > "),
            blocks.join("; ")
        );
    }
    let _ = writeln!(o, "\nBalance at N = {}:", p.participants);
    for b in &p.balance {
        let counts: Vec<String> = b.counts.iter().map(|(_, c)| c.to_string()).collect();
        let verdict = match (b.how.as_str(), b.balanced, b.balanced_every) {
            ("fixed", ..) => "one fixed order".to_string(),
            ("random", ..) => "random orders: balanced only by chance".to_string(),
            (_, true, Some(k)) => format!("balanced (at every multiple of {k})"),
            (_, _, Some(k)) => format!("NOT balanced: use a multiple of {k} participants"),
            _ => String::new(),
        };
        let _ = writeln!(
            o,
            "  {} ({}): {} over {} orders: {verdict}",
            b.factor,
            b.how,
            counts.join(", "),
            b.counts.len()
        );
    }
    for note in &p.notes {
        let _ = writeln!(o, "  note: {note}");
    }
    o
}
