//! `influence-sim check PROTOCOL`: validate a protocol and show what it will do, writing nothing.

use crate::study::counterbalance;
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
    let n = args
        .participants
        .map_or_else(|| counterbalance::cycle(&study), |n| n as usize);
    let mut p = preview(&study, n).map_err(anyhow::Error::msg)?;
    let source = std::fs::read_to_string(&args.protocol).unwrap_or_default();
    p.notes.extend(protocol::spelling_notes(&source));
    if args.json {
        println!("{}", serde_json::to_string_pretty(&p)?);
    } else {
        print!("{}", text(&p, &args.protocol.display().to_string()));
    }
    Ok(())
}

/// m:ss, or h:mm:ss from an hour on.
fn clock(s: f64) -> String {
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
    } else {
        format!("{}:{:02}", s / 60, s % 60)
    }
}

/// `text` broken at spaces into lines of at most 100 characters: the first after `first`, the
/// others after `first`'s width of spaces and two more.
fn wrap(o: &mut String, first: &str, text: &str) {
    const WIDTH: usize = 100;
    let cont = " ".repeat(first.len() + 2);
    let mut line = first.to_string();
    let mut empty = true;
    for word in text.split(' ').filter(|w| !w.is_empty()) {
        if !empty && line.len() + 1 + word.len() > WIDTH {
            let _ = writeln!(o, "{line}");
            line = cont.clone();
            empty = true;
        }
        if !empty {
            line.push(' ');
        }
        line.push_str(word);
        empty = false;
    }
    let _ = writeln!(o, "{line}");
}

fn plural(n: usize, unit: &str) -> String {
    if n == 1 {
        format!("1 {unit}")
    } else {
        format!("{n} {unit}s")
    }
}

/// The preview as a researcher reads it, in lines of at most 100 characters.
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
    for line in &p.timeline {
        let what = match &line.unit {
            Some(unit) => format!("{}: {}", line.what, plural(line.count, unit)),
            None => line.what.clone(),
        };
        let head = format!(
            "  {:>7}  {:>7}  ",
            clock(line.starts_s),
            clock(line.seconds)
        );
        wrap(&mut o, &head, &what);
    }
    let _ = writeln!(o);
    wrap(
        &mut o,
        "",
        &format!(
            "Estimated length: about {} ({} recorded trials, {} practice drives; {} of driving \
             at most). It assumes that:",
            minutes(e.total_s),
            e.recorded_trials,
            e.practice_trials,
            minutes(e.driving_s)
        ),
    );
    for a in &p.assumptions {
        wrap(&mut o, "  - ", a);
    }
    let _ = writeln!(
        o,
        "\nOrders of participants 1..{} (row: the manifest's latin_square_row):",
        p.participants
    );
    for po in &p.orders {
        let row = po.row.map_or(String::new(), |r| format!(" (row {r})"));
        let _ = writeln!(
            o,
            "  {}{row}: {}",
            po.participant,
            po.conditions.join(" > ")
        );
        let blocks: Vec<String> = po
            .conditions
            .iter()
            .zip(&po.blocks)
            .filter(|(_, bs)| bs.len() > 1)
            .map(|(c, bs)| format!("{c}: {}", bs.join(" > ")))
            .collect();
        if !blocks.is_empty() {
            wrap(&mut o, "      blocks ", &blocks.join("; "));
        }
    }
    let _ = writeln!(o, "\nBalance at N = {}:", p.participants);
    for b in &p.balance {
        let verdict = match (b.how.as_str(), b.balanced, b.balanced_every) {
            ("fixed", ..) => "one order".to_string(),
            ("random", ..) => "random orders: balanced only by chance".to_string(),
            ("crossed", true, Some(k)) => {
                format!("crossed and balanced (at every multiple of {k})")
            }
            ("crossed", false, Some(k)) => {
                format!("crossed, NOT balanced: use a multiple of {k} participants")
            }
            (_, true, Some(k)) => format!("balanced (at every multiple of {k})"),
            (_, _, Some(k)) => format!("NOT balanced: use a multiple of {k} participants"),
            _ => String::new(),
        };
        wrap(
            &mut o,
            "  ",
            &format!("{} ({}): {verdict}", b.factor, b.how),
        );
        if b.how != "fixed" {
            for (order, n) in b.counts.iter().take(12) {
                wrap(&mut o, &format!("    {n:>4}  "), order);
            }
            if b.counts.len() > 12 {
                let _ = writeln!(
                    o,
                    "      ... {} orders in all (--json lists them)",
                    b.counts.len()
                );
            }
        }
    }
    if let Some(k) = p.all_balanced_every.filter(|_| p.balance.len() > 1) {
        let _ = writeln!(
            o,
            "  every factor above that can be balanced is at every multiple of {k}"
        );
    }
    for note in &p.notes {
        wrap(&mut o, "  note: ", note);
    }
    o
}

/// "about 46 min", or hours and minutes from 90 minutes on.
fn minutes(s: f64) -> String {
    let m = (s / 60.0).round() as u64;
    if m >= 90 {
        format!("{} h {:02} min", m / 60, m % 60)
    } else {
        format!("{m} min")
    }
}
