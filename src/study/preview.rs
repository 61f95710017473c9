//! What a protocol will do, before anyone runs it (`influence-sim check`): the timeline a
//! participant sees with its durations, the session's estimated length and the rules behind it,
//! the orders participants 1..N get, and whether each counterbalanced factor is balanced at N.
//! Nothing is written: the orders are computed as a session computes them (`plan`,
//! `counterbalance`), from participant IDs P01..PN.

use super::counterbalance::{self, balanced_latin_square};
use super::estimate::{self, Estimate, step_s};
use super::plan::{self, Order, Step};
use super::protocol::{Assignment, Ordering, Study};
use serde::Serialize;
use std::collections::BTreeMap;

/// One line of the timeline: a step, or a run of trials of one block, with its expected length.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TimelineLine {
    /// Seconds from the session's start.
    pub starts_s: f64,
    pub what: String,
    /// What the line repeats ("trial", "drive"), None for a single step.
    pub unit: Option<String>,
    /// Steps the line stands for (a block's trials, a practice block's drives), else 1.
    pub count: usize,
    pub seconds: f64,
}

/// The order one participant gets.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParticipantOrder {
    pub participant: String,
    /// The row the session records (`latin_square_row` in the manifest: the participant
    /// number, or the free slot from 0), None when no factor uses a square; each square takes it
    /// modulo its number of rows.
    pub row: Option<u64>,
    pub conditions: Vec<String>,
    /// Per condition, in the participant's condition order: its blocks in order.
    pub blocks: Vec<Vec<String>>,
}

/// How often each possible order of one factor comes up among participants 1..N.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Balance {
    /// "condition order", or "block order in <condition>".
    pub factor: String,
    /// fixed, latin_square or random.
    pub how: String,
    /// Each order (names joined by " > ") and how many participants get it; for a Latin square
    /// every row's order, used or not.
    pub counts: Vec<(String, usize)>,
    pub balanced: bool,
    /// For a Latin square: the smallest N at which it is balanced (its number of rows).
    pub balanced_every: Option<usize>,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Preview {
    pub study: String,
    pub participants: usize,
    pub timeline: Vec<TimelineLine>,
    pub estimate: Estimate,
    pub assumptions: Vec<String>,
    pub orders: Vec<ParticipantOrder>,
    pub balance: Vec<Balance>,
    /// The smallest N at which every factor that can be balanced is (None: none can).
    pub all_balanced_every: Option<usize>,
    pub notes: Vec<String>,
}

/// The preview of `study` for participants P01..P`n`.
pub fn preview(study: &Study, n: usize) -> Result<Preview, String> {
    let ids = participant_ids(n);
    let orders = orders(study, &ids)?;
    let order_1 = match orders.first() {
        Some((o, _)) => o.clone(),
        None => {
            return Err("check needs at least one participant (--participants 1 or more)".into());
        }
    };
    let balance = balance(study, &orders);
    let all_balanced_every = balance
        .iter()
        .filter_map(|b| b.balanced_every)
        .reduce(counterbalance::lcm);
    let notes = notes(study, &orders);
    Ok(Preview {
        study: study.name.clone(),
        participants: n,
        timeline: timeline(study, &plan::steps(study, &order_1)),
        estimate: estimate::estimate(study),
        assumptions: estimate::assumptions(),
        orders: orders.into_iter().map(|(_, o)| o).collect(),
        balance,
        all_balanced_every,
        notes,
    })
}

/// P01..Pn (P01..P99, then P100, ...), as the docs number participants; a random order is
/// seeded by the exact ID, so P01's is not P1's or P001's.
fn participant_ids(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("P{i:02}")).collect()
}

/// Each participant's order as a session would pick it, participants completing in turn (for
/// `assign = "next_free_slot"`, the rows used before).
fn orders(study: &Study, ids: &[String]) -> Result<Vec<(Order, ParticipantOrder)>, String> {
    let n_rows = counterbalance::cycle(study);
    let mut used: Vec<usize> = Vec::new();
    let mut out = Vec::new();
    for id in ids {
        let row = counterbalance::row_for(study.counterbalance.assign, id, n_rows, &used)?;
        if study.counterbalance.assign == Assignment::NextFreeSlot {
            used.push(row as usize);
        }
        let order = Order::for_participant(study, id, study.seed, row);
        let (conditions, blocks) = order.names(study);
        let shown = ParticipantOrder {
            participant: id.clone(),
            row: order.latin_square_row,
            conditions,
            blocks,
        };
        out.push((order, shown));
    }
    Ok(out)
}

/// The steps with each block's trials (and each practice block's drives) on one line.
fn timeline(study: &Study, steps: &[Step]) -> Vec<TimelineLine> {
    let mut out: Vec<TimelineLine> = Vec::new();
    let mut last_group: Option<String> = None;
    let mut at = 0.0;
    for step in steps {
        let (group, what) = describe(study, step);
        let seconds = step_s(study, step);
        match (&group, out.last_mut()) {
            (Some(g), Some(line)) if last_group.as_ref() == Some(g) => {
                line.count += 1;
                line.seconds += seconds;
            }
            _ => out.push(TimelineLine {
                starts_s: at,
                what,
                unit: group
                    .as_ref()
                    .and_then(|g| match g.split(':').next() {
                        Some("practice") => Some("drive"),
                        Some("trial") => Some("trial"),
                        _ => None,
                    })
                    .map(str::to_string),
                count: 1,
                seconds,
            }),
        }
        at += seconds;
        last_group = group;
    }
    out
}

/// A step's line, and the group its repeats share (a block's trials).
fn describe(study: &Study, step: &Step) -> (Option<String>, String) {
    match step {
        Step::Consent => (None, "consent".into()),
        Step::Demographics => {
            let n = study.demographics.as_ref().map_or(0, |d| d.fields.len());
            let fields = if n == 1 { "field" } else { "fields" };
            (None, format!("demographics form ({n} {fields})"))
        }
        Step::Screening { attempt } => {
            let s = study
                .screening
                .as_ref()
                .expect("a screening step has a screening");
            let what = format!(
                "screening questions ({} of {} right to pass)",
                s.pass,
                s.scored()
            );
            match attempt {
                1 => (None, what),
                a => (
                    Some(format!("retry:{a}")),
                    format!("if failed: try {a} (a note, the instructions again, the {what})"),
                ),
            }
        }
        Step::Text { key, .. } if step.is_retry() => {
            let a = key.rsplit(':').next().unwrap_or_default();
            let s = study
                .screening
                .as_ref()
                .expect("a retry step has a screening");
            let what = format!(
                "if failed: try {a} (a note, the instructions again, the screening questions \
                 ({} of {} right to pass))",
                s.pass,
                s.scored()
            );
            (Some(format!("retry:{a}")), what)
        }
        Step::Instructions(i) => (
            None,
            format!("instructions: {}", study.instructions[*i].title),
        ),
        Step::Text { title, text, .. } => {
            let first: String = text
                .split_whitespace()
                .take(8)
                .collect::<Vec<_>>()
                .join(" ");
            let more = if text.split_whitespace().count() > 8 {
                " ..."
            } else {
                ""
            };
            (None, format!("text screen '{title}': \"{first}{more}\""))
        }
        Step::Practice { block, .. } => {
            let b = &study.practice[*block];
            let until = b
                .criterion
                .as_ref()
                .map_or(String::new(), |c| format!(", until {}", c.describe()));
            let what = format!("practice '{}' ({}{until})", b.name, b.scene.name());
            (Some(format!("practice:{block}")), what)
        }
        Step::Trial(slot) => {
            let b = plan::block_of(study, slot);
            let planner = b.planner.as_ref().map_or("no robot", |p| p.name.as_str());
            let choose = b.choose.as_ref().map_or(String::new(), |c| {
                let ids: Vec<&str> = c.options.iter().map(|o| o.id.as_str()).collect();
                let at = c.freeze_tick(b.dt) as f64 * b.dt;
                format!(", watch and choose at {at:.2} s: {}", ids.join("/"))
            });
            let what = format!(
                "condition '{}', block '{}' ({}, {planner}{choose})",
                study.conditions[slot.condition].name,
                b.name,
                b.scene.name()
            );
            (
                Some(format!("trial:{}:{}", slot.condition, slot.block)),
                what,
            )
        }
        Step::Survey { survey, .. } => {
            let s = &study.surveys[*survey];
            (
                None,
                format!("survey '{}' ({} items)", s.name, s.items.len()),
            )
        }
        Step::Break { .. } => (None, "break".into()),
        Step::End => (None, "end".into()),
    }
}

/// The balance of the condition order and of each condition's block order.
fn balance(study: &Study, orders: &[(Order, ParticipantOrder)]) -> Vec<Balance> {
    let cb = &study.counterbalance;
    let names = |c: usize, idx: &[usize]| -> String {
        idx.iter()
            .map(|&b| study.conditions[c].blocks[b].name.as_str())
            .collect::<Vec<_>>()
            .join(" > ")
    };
    let cond_names = |idx: &[usize]| -> String {
        idx.iter()
            .map(|&c| study.conditions[c].name.as_str())
            .collect::<Vec<_>>()
            .join(" > ")
    };
    let mut out = vec![factor(
        "condition order".into(),
        cb.conditions,
        study.conditions.len(),
        orders.iter().map(|(o, _)| o.conditions.clone()).collect(),
        &cond_names,
    )];
    if cb.crossed {
        out.push(crossed(study, orders));
    }
    for (c, cond) in study.conditions.iter().enumerate() {
        if cond.blocks.len() > 1 {
            let mut f = factor(
                format!("block order in {}", cond.name),
                cb.blocks,
                cond.blocks.len(),
                orders.iter().map(|(o, _)| o.blocks[c].clone()).collect(),
                &|idx| names(c, idx),
            );
            if cb.crossed {
                // The block row steps once per cycle of the condition square.
                f.balanced_every = Some(counterbalance::cycle(study));
            }
            out.push(f);
        }
    }
    out
}

fn factor(
    name: String,
    ordering: Ordering,
    n_items: usize,
    seen: Vec<Vec<usize>>,
    label: &dyn Fn(&[usize]) -> String,
) -> Balance {
    let mut counts: BTreeMap<Vec<usize>, usize> = BTreeMap::new();
    let square = balanced_latin_square(n_items);
    if ordering == Ordering::LatinSquare {
        for row in &square {
            counts.insert(row.clone(), 0);
        }
    }
    for o in seen {
        *counts.entry(o).or_default() += 1;
    }
    let ordering = if n_items <= 1 {
        Ordering::Fixed
    } else {
        ordering
    };
    let balanced = match ordering {
        Ordering::Fixed => true,
        Ordering::LatinSquare => {
            let first = counts.values().next().copied();
            counts.values().all(|&c| Some(c) == first)
        }
        Ordering::Random => false,
    };
    let mut counts: Vec<(String, usize)> =
        counts.into_iter().map(|(k, v)| (label(&k), v)).collect();
    if ordering == Ordering::LatinSquare {
        // In the square's row order, as the manifest's rows count.
        counts.sort_by_key(|(k, _)| square.iter().position(|r| label(r) == *k));
    }
    Balance {
        factor: name,
        how: ordering.as_str().into(),
        counts,
        balanced,
        balanced_every: (ordering == Ordering::LatinSquare).then_some(square.len()),
    }
}

/// A condition order and the block orders of each condition (by condition index).
type Pair = (Vec<usize>, Vec<Vec<usize>>);

/// The pairs of condition order and block orders of a crossed design: every pair of one cycle
/// (counted from zero) against those participants get.
fn crossed(study: &Study, orders: &[(Order, ParticipantOrder)]) -> Balance {
    let cycle = counterbalance::cycle(study);
    let key = |o: &Order| (o.conditions.clone(), o.blocks.clone());
    let mut counts: Vec<(Pair, usize)> = (0..cycle as u64)
        .map(|row| {
            (
                key(&Order::for_participant(study, "P1", study.seed, row)),
                0,
            )
        })
        .collect();
    for (o, _) in orders {
        if let Some(slot) = counts.iter_mut().find(|(k, _)| *k == key(o)) {
            slot.1 += 1;
        }
    }
    let label = |(c, b): &Pair| {
        let conds: Vec<&str> = c
            .iter()
            .map(|&i| study.conditions[i].name.as_str())
            .collect();
        let blocks: Vec<String> = c
            .iter()
            .map(|&i| {
                let bs: Vec<&str> = b[i]
                    .iter()
                    .map(|&j| study.conditions[i].blocks[j].name.as_str())
                    .collect();
                bs.join(" > ")
            })
            .collect();
        format!("{} | {}", conds.join(" > "), blocks.join("; "))
    };
    let first = counts.first().map(|(_, n)| *n);
    Balance {
        factor: "condition order x block orders".into(),
        how: "crossed".into(),
        balanced: counts.iter().all(|(_, n)| Some(*n) == first),
        counts: counts.iter().map(|(k, n)| (label(k), *n)).collect(),
        balanced_every: Some(cycle),
    }
}

/// What a researcher should know about the design that the counts alone do not say.
fn notes(study: &Study, orders: &[(Order, ParticipantOrder)]) -> Vec<String> {
    let cb = &study.counterbalance;
    let mut out = Vec::new();
    let blocks_vary = study.conditions.iter().any(|c| c.blocks.len() > 1);
    if cb.conditions == Ordering::LatinSquare
        && cb.blocks == Ordering::LatinSquare
        && !cb.crossed
        && study.conditions.len() > 1
        && blocks_vary
    {
        let joint: std::collections::BTreeSet<(&Vec<usize>, &Vec<Vec<usize>>)> = orders
            .iter()
            .map(|(o, _)| (&o.conditions, &o.blocks))
            .collect();
        let conds: std::collections::BTreeSet<&Vec<usize>> =
            orders.iter().map(|(o, _)| &o.conditions).collect();
        if joint.len() == conds.len() {
            out.push(
                "the block orders are tied to the condition order: one Latin-square row (the \
                 participant's) picks both, so each condition order always comes with the same \
                 block orders; crossed = true in [counterbalance] crosses them"
                    .into(),
            );
        }
    }
    let random = cb.conditions == Ordering::Random || cb.blocks == Ordering::Random;
    if random {
        out.push(
            "a random order is seeded by the exact participant ID: P01, P1 and P001 get \
             different orders"
                .into(),
        );
    }
    if cb.assign == Assignment::NextFreeSlot {
        out.push(
            "next_free_slot: these orders assume an empty data folder and sessions that complete \
             one after another; an unfinished session does not use up its slot"
                .into(),
        );
    }
    if cb.assign == Assignment::ParticipantNumber && cb.conditions == Ordering::LatinSquare {
        out.push(
            "the order is picked by participant number (P01, P02, ...): number participants \
             without gaps for the counts above to hold"
                .into(),
        );
    }
    out
}
