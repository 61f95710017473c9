//! Checking a block's watch-and-choose table (`[conditions.blocks.choose]`, the paper's online
//! arm): when the scene freezes, the options and what each makes the car do.

use super::checks::{V, Validator};
use super::raw::RawChoose;
use super::types::*;
use std::collections::BTreeSet;
use toml::Spanned;

/// Most options: one per digit key, 1 to 9.
pub const MAX_OPTIONS: usize = 9;
/// Most characters of an option's label and of the prompt: a line a participant reads at once.
pub const MAX_LABEL: usize = 200;
pub const MAX_PROMPT: usize = 1000;

impl Validator<'_> {
    /// The block's choose table. `block` is the block as built so far (its length and scene
    /// bound the freeze time and the speeds).
    pub(super) fn choose(&self, raw: &Spanned<RawChoose>, block: &Block) -> V<Choose> {
        let r = raw.get_ref();
        let name = &block.name;
        let drive_s = block.steps as f64 * block.dt;
        if block.steps < 2 {
            return Err(self.err(
                raw.span(),
                format!("block '{name}': its trials are one tick long, too short to freeze in"),
                "make the trials longer (steps, at least 2), or remove the choose table",
            ));
        }
        let last = (block.steps as f64 - 1.0) * block.dt;
        // An example freeze time that is always in range: 1 s, or the middle of a short trial.
        let example = if last >= 1.0 {
            1.0
        } else {
            (last / 2.0).max(block.dt)
        };
        let freeze = r.freeze_s.as_ref().ok_or_else(|| {
            self.err(
                raw.span(),
                format!("block '{name}': a choose table needs freeze_s"),
                format!(
                    "add freeze_s = {example:.2} (seconds into the trial at which the scene \
                     freezes and the question is asked; less than the trial's {drive_s:.2} s)"
                ),
            )
        })?;
        let f = *freeze.get_ref();
        // Rounded to a whole tick, as the trial freezes.
        let ticks = (f / block.dt).round();
        if !(f.is_finite() && ticks >= 1.0 && ticks <= block.steps as f64 - 1.0) {
            return Err(self.err(
                freeze.span(),
                format!("block '{name}': freeze_s = {f} is not a time within the trial"),
                format!(
                    "set freeze_s from {:.2} (one tick) to {last:.2} s (one tick before the \
                     trial's end), e.g. {example:.2}",
                    block.dt
                ),
            ));
        }
        let prompt = r
            .prompt
            .clone()
            .filter(|p| !p.trim().is_empty())
            .unwrap_or_else(|| "What do you do?".into());
        if prompt.chars().count() > MAX_PROMPT {
            return Err(self.err(
                raw.span(),
                format!("block '{name}': the choose prompt is longer than {MAX_PROMPT} characters"),
                "shorten the prompt; put longer explanations in the block's text",
            ));
        }
        let options = self.choice_options(raw, block)?;
        Ok(Choose {
            freeze_s: f,
            prompt,
            options,
        })
    }

    fn choice_options(&self, raw: &Spanned<RawChoose>, block: &Block) -> V<Vec<ChoiceOption>> {
        let name = &block.name;
        let example = "options = [{ id = \"yield\", label = \"Let it go first\", manoeuvre = \
                       \"yield\" }, { id = \"pass\", label = \"Try to pass it\", manoeuvre = \
                       \"pass\" }]";
        let Some(list) = &raw.get_ref().options else {
            return Err(self.err(
                raw.span(),
                format!("block '{name}': a choose table needs options"),
                format!("add {example}"),
            ));
        };
        let n = list.get_ref().len();
        if !(2..=MAX_OPTIONS).contains(&n) {
            return Err(self.err(
                list.span(),
                format!(
                    "block '{name}': the choose table has {n} option{}",
                    if n == 1 { "" } else { "s" }
                ),
                format!("give 2 to {MAX_OPTIONS} options (one per digit key), e.g. {example}"),
            ));
        }
        let top = block.scene.build().human_car.max_speed;
        let mut seen = BTreeSet::new();
        let mut out = Vec::new();
        for o in list.get_ref() {
            let raw_o = o.get_ref();
            let id = self.unique_identifier(
                &raw_o.id,
                "choice option id",
                &mut seen,
                "give each option of a choose table its own id",
            )?;
            let manoeuvre = match raw_o.manoeuvre.as_ref().map(|m| (m, m.get_ref().as_str())) {
                Some((_, "yield")) => Manoeuvre::Yield,
                Some((_, "pass")) => Manoeuvre::Pass,
                Some((m, other)) => {
                    return Err(self.err(
                        m.span(),
                        format!("option '{id}': manoeuvre = \"{other}\" is not a manoeuvre"),
                        "write manoeuvre = \"yield\" (slow down, let the autonomous car go \
                         first) or \"pass\" (speed up and try to go first)",
                    ));
                }
                None => {
                    return Err(self.err(
                        o.span(),
                        format!("option '{id}' has no manoeuvre"),
                        "add manoeuvre = \"yield\" or manoeuvre = \"pass\": what the car does \
                         once the participant picks it",
                    ));
                }
            };
            let label = raw_o
                .label
                .clone()
                .filter(|l| !l.trim().is_empty())
                .unwrap_or_else(|| id.clone());
            if label.chars().count() > MAX_LABEL {
                return Err(self.err(
                    o.span(),
                    format!("option '{id}': its label is longer than {MAX_LABEL} characters"),
                    "shorten the label; put longer explanations in the prompt or the block's text",
                ));
            }
            let speed = match &raw_o.speed {
                None => None,
                Some(s) if s.get_ref().is_finite() && (0.0..=top).contains(s.get_ref()) => {
                    Some(*s.get_ref())
                }
                Some(s) => {
                    return Err(self.err(
                        s.span(),
                        format!("option '{id}': speed = {} is out of range", s.get_ref()),
                        format!(
                            "set speed from 0 to {top} m/s (the car's top speed in the {}), or \
                             leave it out for the manoeuvre's default",
                            block.scene.name()
                        ),
                    ));
                }
            };
            out.push(ChoiceOption {
                id,
                label,
                manoeuvre,
                speed,
            });
        }
        Ok(out)
    }
}
