//! The figures of the robot's belief over the trials of each block (beliefs.csv).

use super::chart::PALETTE;
use super::figures::{Band, Panel, condition_bands, lines_with_bands};
use crate::analysis::results::Analysis;
use anyhow::Result;
use std::path::Path;

/// The robot's belief: `belief_entropy.png` (each variable's entropy over the trials of a
/// block, per condition, mean ± s.e. over participants) and, per participant,
/// `belief_phi_<participant>.png` (P(phi) of every rule over the trials of each block).
pub fn beliefs(
    a: &Analysis,
    points: &[crate::analysis::beliefs::BeliefPoint],
    out: &Path,
) -> Result<Vec<String>> {
    let mut written = Vec::new();
    if a.belief_entropy.is_empty() {
        return Ok(written);
    }
    let mut variables: Vec<&str> = a
        .belief_entropy
        .iter()
        .map(|e| e.variable.as_str())
        .collect();
    variables.sort();
    variables.dedup();
    let panels: Vec<Panel> = variables
        .iter()
        .map(|v| {
            let points: Vec<_> = a
                .belief_entropy
                .iter()
                .filter(|e| &e.variable == v)
                .map(|e| {
                    let x = e.trial_in_block as f64;
                    (e.condition.as_str(), x, e.mean_bits, e.se_bits)
                })
                .collect();
            Panel {
                title: format!("P({v})"),
                bands: condition_bands(a, &points),
            }
        })
        .collect();
    lines_with_bands(
        &out.join("belief_entropy.png"),
        "Entropy of the robot's belief after each trial (mean ± s.e.)",
        "Trial (number within its block, 1 = first)",
        "Entropy (bits; 0 = certain)",
        &panels,
        None,
    )?;
    written.push("belief_entropy.png".to_string());
    let mut people: Vec<&str> = points.iter().map(|p| p.participant.as_str()).collect();
    people.sort();
    people.dedup();
    for who in people {
        let mine: Vec<_> = points
            .iter()
            .filter(|p| p.participant == who && p.variable == "phi")
            .collect();
        let mut blocks: Vec<&str> = mine.iter().map(|p| p.block.as_str()).collect();
        blocks.dedup();
        // The rules the robot ever found likeliest get a colour and a name; the rest are drawn
        // too, in grey, as "other rules" (a legend of 19 names would not fit).
        let mut rules: Vec<(&str, f64)> = Vec::new();
        for p in &mine {
            match rules.iter_mut().find(|(r, _)| *r == p.value) {
                Some((_, top)) => *top = top.max(p.probability),
                None => rules.push((p.value.as_str(), p.probability)),
            }
        }
        rules.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(b.0)));
        const NAMED: usize = 4;
        let grey = PALETTE.len() - 1;
        let panels: Vec<Panel> = blocks
            .iter()
            .map(|b| Panel {
                title: b.to_string(),
                bands: rules
                    .iter()
                    .enumerate()
                    .rev()
                    .map(|(k, (r, _))| Band {
                        label: if k < NAMED {
                            format!("phi = {r}")
                        } else {
                            format!("{} other rules", rules.len() - NAMED)
                        },
                        colour: if k < NAMED { k } else { grey },
                        points: mine
                            .iter()
                            .filter(|p| p.block == *b && p.value == *r)
                            .map(|p| (p.trial_in_block as f64, p.probability, 0.0))
                            .collect(),
                    })
                    .collect(),
            })
            .collect();
        if panels.is_empty() {
            continue;
        }
        // A pooled subject is `study/participant`: one file name, not a folder.
        let name = format!("belief_phi_{}.png", who.replace(['/', '\\'], "_"));
        lines_with_bands(
            &out.join(&name),
            &format!("Participant {who}: the robot's P(phi) after each trial"),
            "Trial (number within its block, 1 = first)",
            "Probability of the adaptation rule phi",
            &panels,
            Some((0.0, 1.0)),
        )?;
        written.push(name);
    }
    Ok(written)
}
