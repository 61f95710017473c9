//! A session as a fixed list of steps, computed from the study and the participant's order.
//!
//! The list is a pure function of (study, order), so a resumed session rebuilds exactly the list
//! the interrupted one followed and continues at the first step after the last one finished.

use super::counterbalance;
use super::protocol::{Block, Ordering, Study};
use serde::{Deserialize, Serialize};

/// The participant's order: condition indices, and for each condition its block indices.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Order {
    pub conditions: Vec<usize>,
    /// Indexed by condition index (not position).
    pub blocks: Vec<Vec<usize>>,
    pub latin_square_row: Option<u64>,
}

impl Order {
    /// The order for a participant whose Latin-square row is `row`.
    pub fn for_participant(study: &Study, participant: &str, seed: u64, row: u64) -> Order {
        let cb = &study.counterbalance;
        let conditions = counterbalance::order(
            study.conditions.len(),
            cb.conditions,
            row,
            seed,
            participant,
            0,
        );
        let block_row = Self::block_row(study, row);
        let blocks = study
            .conditions
            .iter()
            .enumerate()
            .map(|(i, c)| {
                counterbalance::order(
                    c.blocks.len(),
                    cb.blocks,
                    block_row,
                    seed,
                    participant,
                    1 + i as u64,
                )
            })
            .collect();
        let uses_square =
            cb.conditions == Ordering::LatinSquare || cb.blocks == Ordering::LatinSquare;
        Order {
            conditions,
            blocks,
            latin_square_row: uses_square.then_some(row),
        }
    }

    /// The row the block squares take. Crossed: the condition row (row mod R_c) plus the
    /// cycle's turn (row div R_c), so that over R_b turns each condition row meets every block
    /// row once, and within one turn the block rows still alternate (an incomplete cycle stays
    /// near balance on both factors). Otherwise the participant row itself: tied to the
    /// condition order.
    fn block_row(study: &Study, row: u64) -> u64 {
        if !study.counterbalance.crossed {
            return row;
        }
        let rows = counterbalance::condition_rows(study) as u64;
        row % rows + row / rows
    }

    /// Each square's row of a crossed design, from 0 (None without crossing): the condition
    /// square's, and the block squares' within one cycle (each block square takes it modulo its
    /// own rows).
    pub fn square_rows(study: &Study, row: u64) -> Option<crate::study::log::SquareRows> {
        let rows = counterbalance::condition_rows(study) as u64;
        let blocks = counterbalance::block_cycle(study) as u64;
        study
            .counterbalance
            .crossed
            .then_some(crate::study::log::SquareRows {
                conditions: row % rows,
                blocks: Self::block_row(study, row) % blocks,
            })
    }

    /// Condition names in order, and each one's block names in order (for the manifest).
    pub fn names(&self, study: &Study) -> (Vec<String>, Vec<Vec<String>>) {
        let conds = self
            .conditions
            .iter()
            .map(|&c| study.conditions[c].name.clone())
            .collect();
        let blocks = self
            .conditions
            .iter()
            .map(|&c| {
                self.blocks[c]
                    .iter()
                    .map(|&b| study.conditions[c].blocks[b].name.clone())
                    .collect()
            })
            .collect();
        (conds, blocks)
    }

    /// The order back from the manifest's names.
    pub fn from_names(
        study: &Study,
        conditions: &[String],
        blocks: &[Vec<String>],
        latin_square_row: Option<u64>,
    ) -> anyhow::Result<Order> {
        let find_c = |n: &String| {
            study
                .conditions
                .iter()
                .position(|c| &c.name == n)
                .ok_or_else(|| {
                    anyhow::anyhow!("manifest names condition '{n}', which the protocol lacks")
                })
        };
        let cidx = conditions
            .iter()
            .map(find_c)
            .collect::<anyhow::Result<Vec<_>>>()?;
        let mut bidx = vec![Vec::new(); study.conditions.len()];
        for (pos, &c) in cidx.iter().enumerate() {
            let names = blocks.get(pos).cloned().unwrap_or_default();
            bidx[c] = names
                .iter()
                .map(|n| {
                    study.conditions[c]
                        .blocks
                        .iter()
                        .position(|b| &b.name == n)
                        .ok_or_else(|| {
                            anyhow::anyhow!("manifest names block '{n}', which the protocol lacks")
                        })
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
        }
        Ok(Order {
            conditions: cidx,
            blocks: bidx,
            latin_square_row,
        })
    }
}

/// A recorded trial's place in the session.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrialSlot {
    pub condition: usize,
    pub block: usize,
    /// 1-based positions in the participant's order.
    pub condition_position: usize,
    pub block_position: usize,
    /// 1-based.
    pub trial_in_block: usize,
    pub trial_overall: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    /// The consent screen (first, when the protocol has `[consent]`).
    Consent,
    Demographics,
    Instructions(usize),
    /// A text screen before a condition or block (`key` names it in events.log).
    Text {
        key: String,
        title: String,
        text: String,
    },
    /// Try `attempt` (1-based) of the screening form.
    Screening {
        attempt: u32,
    },
    /// Practice trial `trial` (1-based) of practice block `block`; `index` counts all practice
    /// trials (for seeds).
    Practice {
        block: usize,
        trial: usize,
        index: usize,
    },
    Trial(TrialSlot),
    Survey {
        survey: usize,
        condition: usize,
        condition_position: usize,
    },
    Break {
        after_position: usize,
    },
    End,
}

impl Step {
    /// The step's name in events.log (`step_done <key>`).
    pub fn key(&self, study: &Study) -> String {
        match self {
            Step::Consent => "consent".into(),
            Step::Demographics => "demographics".into(),
            Step::Instructions(i) => format!("instructions:{i}"),
            Step::Screening { attempt } => format!("screening:{attempt}"),
            Step::Text { key, .. } => key.clone(),
            Step::Practice { block, trial, .. } => {
                format!("practice:{}:{trial}", study.practice[*block].name)
            }
            Step::Trial(t) => format!("trial:{}", t.trial_overall),
            Step::Survey {
                survey, condition, ..
            } => format!(
                "survey:{}:{}",
                study.surveys[*survey].name, study.conditions[*condition].name
            ),
            Step::Break { after_position } => format!("break:{after_position}"),
            Step::End => "end".into(),
        }
    }
}

/// The screening form's tries: before each retry, a note and the instructions again (each
/// with a key of its own, so that resume knows which showing was finished). The session skips
/// the retries of a participant who passed.
fn screening_steps(study: &Study, out: &mut Vec<Step>) {
    let Some(s) = &study.screening else {
        return;
    };
    for attempt in 1..=1 + s.retries {
        if attempt > 1 {
            out.push(Step::Text {
                key: format!("screening:retry:{attempt}"),
                title: s.title.clone(),
                text: s.retry_text.clone(),
            });
            for (i, ins) in study.instructions.iter().enumerate() {
                out.push(Step::Text {
                    key: format!("instructions:{i}:attempt:{attempt}"),
                    title: ins.title.clone(),
                    text: ins.text.clone(),
                });
            }
        }
        out.push(Step::Screening { attempt });
    }
}

impl Step {
    /// A step of a screening retry (its note, the instructions again, the form again): run
    /// only for a participant who failed the try before.
    pub fn is_retry(&self) -> bool {
        match self {
            Step::Screening { attempt } => *attempt > 1,
            Step::Text { key, .. } => {
                key.starts_with("screening:retry:") || key.contains(":attempt:")
            }
            _ => false,
        }
    }
}

pub fn block_of<'a>(study: &'a Study, slot: &TrialSlot) -> &'a Block {
    &study.conditions[slot.condition].blocks[slot.block]
}

/// Every step of the session, in order.
pub fn steps(study: &Study, order: &Order) -> Vec<Step> {
    let mut out = Vec::new();
    if study.consent.is_some() {
        out.push(Step::Consent);
    }
    if study.demographics.is_some() {
        out.push(Step::Demographics);
    }
    out.extend((0..study.instructions.len()).map(Step::Instructions));
    screening_steps(study, &mut out);
    let mut practice_index = 0;
    for (p, block) in study.practice.iter().enumerate() {
        if !block.text.is_empty() {
            out.push(Step::Text {
                key: format!("text:{}", block.name),
                title: "Practice".into(),
                text: block.text.clone(),
            });
        }
        for t in 1..=block.trials {
            practice_index += 1;
            out.push(Step::Practice {
                block: p,
                trial: t,
                index: practice_index,
            });
        }
    }
    let mut overall = 0;
    let n = order.conditions.len();
    for (cpos, &c) in order.conditions.iter().enumerate() {
        let cond = &study.conditions[c];
        if !cond.text.is_empty() {
            out.push(Step::Text {
                key: format!("text:{}", cond.name),
                title: format!("Part {} of {n}", cpos + 1),
                text: cond.text.clone(),
            });
        }
        for (bpos, &b) in order.blocks[c].iter().enumerate() {
            let block = &cond.blocks[b];
            if !block.text.is_empty() {
                out.push(Step::Text {
                    key: format!("text:{}", block.name),
                    title: String::new(),
                    text: block.text.clone(),
                });
            }
            for t in 1..=block.trials {
                overall += 1;
                out.push(Step::Trial(TrialSlot {
                    condition: c,
                    block: b,
                    condition_position: cpos + 1,
                    block_position: bpos + 1,
                    trial_in_block: t,
                    trial_overall: overall,
                }));
            }
        }
        if let Some(survey) = cond.survey {
            out.push(Step::Survey {
                survey,
                condition: c,
                condition_position: cpos + 1,
            });
        }
        if cpos + 1 < n && study.session.break_between_conditions_s > 0.0 {
            out.push(Step::Break {
                after_position: cpos + 1,
            });
        }
    }
    out.push(Step::End);
    out
}
