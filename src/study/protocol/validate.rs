//! Stage 2 of reading a protocol: checking the file as written (`raw`) and building the
//! validated [`Study`]: inheritance of settings (block > condition > [defaults]), ranges, names,
//! planners. Every refusal names the field, its line and a fix.

use super::checks::{V, Validator};
use super::questions::Form;
use super::raw::*;
use super::types::*;
use crate::planners;
use crate::world::{Model, RewardWeights, SceneKind};
use std::collections::BTreeSet;
use std::ops::Range;
use toml::Spanned;

/// A block's settings after inheritance: block > condition > [defaults] > built-in default.
pub(super) struct Inherited<'a> {
    dt: Option<&'a Spanned<f64>>,
    steps: Option<&'a Spanned<i64>>,
    planning_period: Option<&'a Spanned<i64>>,
    score_display: Option<bool>,
    jitter: Option<bool>,
    reward: Option<&'a Spanned<RewardWeights>>,
    vehicle: Option<Model>,
}

impl Validator<'_> {
    pub(super) fn study(&self, raw: RawProtocol) -> V<Study> {
        let name = self.identifier(&raw.study.name, "study name")?;
        let d = &raw.defaults;
        let defaults = Inherited {
            dt: d.dt.as_ref(),
            steps: d.steps.as_ref(),
            planning_period: d.planning_period.as_ref(),
            score_display: d.score_display,
            jitter: d.jitter,
            reward: d.reward.as_ref(),
            vehicle: d.vehicle,
        };
        let mut names = BTreeSet::new();
        self.at_most(&raw.conditions, limits::LIST, "conditions")?;
        for (what, n) in [
            ("[[practice]] blocks", raw.practice.len()),
            ("[[instructions]] screens", raw.instructions.len()),
            ("[[surveys]]", raw.surveys.len()),
        ] {
            if n > limits::LIST {
                return Err(self.err(
                    0..0,
                    format!(
                        "{n} {what} is more than the {} a protocol may have",
                        limits::LIST
                    ),
                    format!("use at most {}", limits::LIST),
                ));
            }
        }
        let surveys = self.surveys(&raw.surveys)?;
        let session = self.session(&raw.session)?;
        let practice = raw
            .practice
            .iter()
            .map(|p| self.practice(p, &defaults, &mut names, &session))
            .collect::<V<Vec<_>>>()?;
        if raw.conditions.get_ref().is_empty() {
            return Err(self.err(
                raw.conditions.span(),
                "the protocol has no conditions",
                "add at least one [[conditions]] table with a [[conditions.blocks]] table",
            ));
        }
        let mut condition_names = BTreeSet::new();
        let conditions = raw
            .conditions
            .get_ref()
            .iter()
            .map(|c| {
                let cname = self.unique_identifier(
                    &c.name,
                    "condition name",
                    &mut condition_names,
                    "give every condition its own name",
                )?;
                self.condition(c, cname, &defaults, &surveys, &mut names)
            })
            .collect::<V<Vec<_>>>()?;
        let driving_s: f64 = practice
            .iter()
            .chain(conditions.iter().flat_map(|c| &c.blocks))
            .map(|b| b.trials as f64 * b.steps as f64 * b.dt)
            .sum();
        if driving_s > limits::SESSION_S {
            // The sum has no line of its own: name the block that drives longest.
            let longest = practice
                .iter()
                .chain(conditions.iter().flat_map(|c| &c.blocks))
                .map(|b| (b.trials as f64 * b.steps as f64 * b.dt, b))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            let longest = longest.map_or(String::new(), |(s, b)| {
                format!(
                    "; the longest block, '{}', drives {:.1} hours ({} trials x {} steps x dt {})",
                    b.name,
                    s / 3600.0,
                    b.trials,
                    b.steps,
                    b.dt
                )
            });
            return Err(self.err(
                raw.conditions.span(),
                format!(
                    "the session drives {:.1} hours (every trial's steps x dt, practice \
                     included), more than {} hours{longest}",
                    driving_s / 3600.0,
                    limits::SESSION_S / 3600.0
                ),
                "lower trials or steps (a block's, or [defaults] steps, which every block \
                 inherits), or split the study into several sessions (protocols)",
            ));
        }
        Ok(Study {
            name,
            title: raw.study.title.clone(),
            seed: raw.study.seed,
            counterbalance: self.counterbalance(&raw.counterbalance, &conditions)?,
            session,
            consent: raw.consent.as_ref().map(|c| self.consent(c)).transpose()?,
            demographics: raw
                .demographics
                .as_ref()
                .map(|d| self.demographics(d))
                .transpose()?,
            instructions: raw
                .instructions
                .iter()
                .map(|i| Instructions {
                    title: i.title.clone(),
                    text: i.text.clone(),
                })
                .collect(),
            screening: raw
                .screening
                .as_ref()
                .map(|s| self.screening(s))
                .transpose()?,
            practice,
            surveys,
            conditions,
        })
    }

    fn counterbalance(&self, c: &RawCounterbalance, conditions: &[Condition]) -> V<Counterbalance> {
        let out = Counterbalance {
            conditions: c.conditions.unwrap_or(Ordering::LatinSquare),
            blocks: c.blocks.unwrap_or(Ordering::Fixed),
            assign: c.assign.unwrap_or(Assignment::ParticipantNumber),
            crossed: c.crossed.as_ref().is_some_and(|x| *x.get_ref()),
        };
        let Some(crossed) = c.crossed.as_ref().filter(|x| *x.get_ref()) else {
            return Ok(out);
        };
        for (field, o, given) in [
            ("conditions", out.conditions, c.conditions.is_some()),
            ("blocks", out.blocks, c.blocks.is_some()),
        ] {
            if o != Ordering::LatinSquare {
                let how = if given { "" } else { " (the default)" };
                return Err(self.err(
                    crossed.span(),
                    format!(
                        "crossed = true crosses two Latin squares, but {field} is \"{}\"{how}",
                        o.as_str()
                    ),
                    format!(
                        "set {field} = \"latin_square\" in [counterbalance], or remove crossed"
                    ),
                ));
            }
        }
        if conditions.len() < 2 || conditions.iter().all(|c| c.blocks.len() < 2) {
            return Err(self.err(
                crossed.span(),
                "crossed = true needs two conditions or more and a condition with two blocks or \
                 more: with one order on either side there is nothing to cross",
                "remove crossed, or add the conditions or blocks to cross",
            ));
        }
        Ok(out)
    }

    fn session(&self, s: &RawSession) -> V<SessionSettings> {
        let countdown_s = self.seconds(
            s.countdown_s.as_ref(),
            3.0,
            limits::COUNTDOWN_S,
            "countdown_s",
        )?;
        let brk = self.seconds(
            s.break_between_conditions_s.as_ref(),
            0.0,
            limits::BREAK_S,
            "break_between_conditions_s",
        )?;
        Ok(SessionSettings {
            countdown_s,
            countdown_every_trial: s.countdown_every_trial.unwrap_or(false),
            break_between_conditions_s: brk,
            end_text: s
                .end_text
                .clone()
                .unwrap_or_else(|| "Thank you! The session is over.".into()),
            permissions: s.permissions.unwrap_or_default(),
        })
    }

    fn seconds(&self, v: Option<&Spanned<f64>>, default: f64, max: f64, what: &str) -> V<f64> {
        let Some(v) = v else { return Ok(default) };
        let x = *v.get_ref();
        if !(x.is_finite() && (0.0..=max).contains(&x)) {
            return Err(self.err(
                v.span(),
                format!("{what} = {x} is not a duration from 0 to {max} seconds"),
                format!("set {what} to 0 (none) up to {max} seconds"),
            ));
        }
        Ok(x)
    }

    fn surveys(&self, raw: &[RawSurvey]) -> V<Vec<SurveySpec>> {
        let mut names = BTreeSet::new();
        raw.iter()
            .map(|s| {
                let name = self.unique_identifier(
                    &s.name,
                    "survey name",
                    &mut names,
                    "give every [[surveys]] table its own name",
                )?;
                self.at_most(&s.items, limits::LIST, "survey items")?;
                let scale = *s.scale.get_ref();
                if !(2..=11).contains(&scale) {
                    return Err(self.err(
                        s.scale.span(),
                        format!("survey '{name}': scale = {scale} is not a Likert scale"),
                        "use scale = 7 (the paper's 1-to-7 items), or 2 to 11 points",
                    ));
                }
                if s.items.get_ref().is_empty() {
                    return Err(self.err(
                        s.items.span(),
                        format!("survey '{name}' has no items"),
                        "add [[surveys.items]] tables with id, text, left and right",
                    ));
                }
                let (items, tlx) =
                    self.questions(&s.items, &format!("survey '{name}'"), Form::Survey)?;
                Ok(SurveySpec {
                    name,
                    title: s.title.clone(),
                    scale: scale as u8,
                    items,
                    tlx,
                    random_order: s.order == Some(ItemOrder::Random),
                })
            })
            .collect()
    }

    fn consent(&self, c: &RawConsent) -> V<Consent> {
        if c.text.get_ref().trim().is_empty() {
            return Err(self.err(
                c.text.span(),
                "the consent screen has no text",
                "write what the participant agrees to in text = \"\"\"...\"\"\"",
            ));
        }
        let or = |v: &Option<String>, d: &str| {
            v.clone()
                .filter(|s| !s.trim().is_empty())
                .unwrap_or_else(|| d.to_string())
        };
        Ok(Consent {
            title: c.title.clone(),
            text: c.text.get_ref().clone(),
            agree: or(
                &c.agree,
                "I have read the information above and agree to take part.",
            ),
            declined_text: or(
                &c.declined_text,
                "You chose not to take part. Nothing but that choice was recorded. Thank you \
                 for your time.",
            ),
        })
    }

    fn demographics(&self, d: &RawDemographics) -> V<Demographics> {
        self.at_most(&d.fields, limits::LIST, "demographics fields")?;
        let (fields, _) = self.questions(&d.fields, "the demographics form", Form::Demographics)?;
        Ok(Demographics {
            title: d.title.clone(),
            fields,
        })
    }

    fn unique_block_name(&self, name: &Spanned<String>, names: &mut BTreeSet<String>) -> V<String> {
        self.unique_identifier(
            name,
            "block name",
            names,
            "block names (practice and trial blocks) must be unique: they name the rows of \
             trials.csv; rename one",
        )
    }

    fn scene(&self, s: &Spanned<String>) -> V<SceneKind> {
        s.get_ref().parse::<SceneKind>().map_err(|msg| {
            self.err(
                s.span(),
                msg,
                "set scene = \"highway\", \"intersection\" or \"roundabout\"",
            )
        })
    }

    fn planner(&self, name: &Spanned<String>, params: &toml::Table) -> V<PlannerSpec> {
        let n = &planners::canonical_name(name.get_ref());
        check_planner_name(n).map_err(|(m, f)| self.err(name.span(), m, f))?;
        if planners::NAMES.contains(&n.as_str()) {
            // Building catches bad parameters now rather than in the middle of a session.
            planners::build(n, params, 0).map_err(|e| {
                let e = format!("{e:#}");
                let why = e.strip_prefix(&format!("planner '{n}': ")).unwrap_or(&e);
                self.err(
                    self.param_span(&e, params, name.span()),
                    format!("planner '{n}' rejects its parameters: {why}"),
                    "fix the parameter in planner_params: docs/planners.md lists each planner's \
                     parameters, their defaults and ranges",
                )
            })?;
        }
        Ok(PlannerSpec {
            name: n.clone(),
            params: params.clone(),
        })
    }

    /// The span of the parameter an error names (the first `key = ` line after the planner's,
    /// for a key of `params` the message quotes), else `fallback`: planner_params is a plain
    /// table, without spans of its own.
    fn param_span(
        &self,
        message: &str,
        params: &toml::Table,
        fallback: Range<usize>,
    ) -> Range<usize> {
        let Some(key) = params
            .keys()
            .find(|k| message.contains(&format!("'{k}'")) || message.contains(&format!("\"{k}\"")))
        else {
            return fallback;
        };
        let mut offset = fallback.start;
        for line in self.text[fallback.start.min(self.text.len())..].split_inclusive('\n') {
            let t = line.trim_start();
            if t.strip_prefix(key.as_str())
                .is_some_and(|r| r.trim_start().starts_with('='))
            {
                let at = offset + (line.len() - t.len());
                return at..at + key.len();
            }
            offset += line.len();
        }
        fallback
    }

    fn dt(&self, v: Option<&Spanned<f64>>) -> V<f64> {
        let Some(v) = v else { return Ok(0.05) };
        let dt = *v.get_ref();
        if !(dt.is_finite() && (limits::DT.0..=limits::DT.1).contains(&dt)) {
            return Err(self.err(
                v.span(),
                format!("dt = {dt} is not a time step"),
                format!(
                    "dt is the physics step in seconds: use {} to {}, e.g. dt = 0.05",
                    limits::DT.0,
                    limits::DT.1
                ),
            ));
        }
        Ok(dt)
    }

    /// A trial's length in ticks: 1 to [`limits::STEPS`], and at most [`limits::TRIAL_S`]
    /// seconds at the block's `dt`.
    fn steps(&self, v: Option<&Spanned<i64>>, dt: f64) -> V<u32> {
        let steps = self.count(
            v,
            200,
            limits::STEPS,
            "steps",
            "steps is the trial length in ticks",
        )?;
        if steps as f64 * dt > limits::TRIAL_S {
            let span = v.map_or(0..0, |v| v.span());
            return Err(self.err(
                span,
                format!(
                    "steps = {steps} at dt = {dt} is a trial of {:.0} s, longer than {} s",
                    steps as f64 * dt,
                    limits::TRIAL_S
                ),
                format!(
                    "a trial may last up to {} s: lower steps or dt",
                    limits::TRIAL_S
                ),
            ));
        }
        Ok(steps)
    }

    /// A whole number in `1..=max` (`what` names the field, `fix` says what it means).
    pub(super) fn count(
        &self,
        v: Option<&Spanned<i64>>,
        default: i64,
        max: i64,
        what: &str,
        fix: &str,
    ) -> V<u32> {
        let Some(v) = v else {
            return Ok(default as u32);
        };
        let n = *v.get_ref();
        if !(1..=max).contains(&n) {
            return Err(self.err(
                v.span(),
                format!("{what} = {n} is out of range: it must be 1 to {max}"),
                format!("{fix} (1 to {max})"),
            ));
        }
        Ok(n as u32)
    }

    /// A list no longer than `max` (conditions, blocks, items...).
    pub(super) fn at_most<T>(&self, list: &Spanned<Vec<T>>, max: usize, what: &str) -> V<()> {
        let n = list.get_ref().len();
        if n > max {
            return Err(self.err(
                list.span(),
                format!("{n} {what} is more than the {max} a protocol may have"),
                format!("use at most {max} {what}; split the study into several protocols"),
            ));
        }
        Ok(())
    }

    fn reward(&self, r: Option<&Spanned<RewardWeights>>) -> V<RewardWeights> {
        let Some(r) = r else {
            return Ok(RewardWeights::default());
        };
        let w = r.get_ref();
        let all = [
            w.robot_human_speed,
            w.robot_collision,
            w.human_speed,
            w.human_off_road,
            w.human_collision,
        ];
        if all
            .iter()
            .any(|x| !(x.is_finite() && x.abs() <= limits::REWARD_WEIGHT))
        {
            return Err(self.err(
                r.span(),
                format!(
                    "a reward weight is not a number from -{0} to {0}",
                    limits::REWARD_WEIGHT
                ),
                format!(
                    "use plain numbers from -{0} to {0} (the paper's are -100 to 1)",
                    limits::REWARD_WEIGHT
                ),
            ));
        }
        Ok(*w)
    }

    fn practice(
        &self,
        p: &RawPractice,
        d: &Inherited,
        names: &mut BTreeSet<String>,
        session: &SessionSettings,
    ) -> V<Block> {
        let name = self.unique_block_name(&p.name, names)?;
        let scene = self.scene(&p.scene)?;
        let dt = self.dt(p.dt.as_ref().or(d.dt))?;
        let steps = self.steps(p.steps.as_ref().or(d.steps), dt)?;
        let trials = match (&p.duration_s, &p.trials) {
            (Some(_), Some(t)) => {
                return Err(self.err(
                    t.span(),
                    format!("practice '{name}' sets both duration_s and trials"),
                    "keep one of them",
                ));
            }
            (None, Some(t)) => self.count(
                Some(t),
                1,
                limits::TRIALS,
                "trials",
                "a practice block needs a number of trials (or duration_s)",
            )? as usize,
            (Some(s), None) => {
                let secs = *s.get_ref();
                if !(secs.is_finite() && secs > 0.0 && secs <= limits::PRACTICE_S) {
                    return Err(self.err(
                        s.span(),
                        format!("practice duration_s = {secs} is not a duration"),
                        format!(
                            "set duration_s to more than 0 and up to {} seconds, e.g. 300",
                            limits::PRACTICE_S
                        ),
                    ));
                }
                (secs / (steps as f64 * dt)).ceil().max(1.0) as usize
            }
            (None, None) => {
                return Err(self.err(
                    p.name.span(),
                    format!("practice '{name}' has neither duration_s nor trials"),
                    "add duration_s = 300 (about five minutes) or trials = N",
                ));
            }
        };
        let planner = match p.robot.get_ref().as_str() {
            "none" => None,
            _ => Some(self.planner(&p.robot, &p.robot_params)?),
        };
        let mut block = Block {
            name,
            condition: String::new(),
            scene,
            trials,
            steps,
            dt,
            planner,
            planning_period: self.count(
                d.planning_period,
                DEFAULT_PLANNING_PERIOD as i64,
                limits::PLANNING_PERIOD,
                "planning_period",
                "planning_period is in ticks between planning calls",
            )?,
            reward: self.reward(d.reward)?,
            score_display: d.score_display.unwrap_or(true),
            jitter: d.jitter.unwrap_or(true),
            vehicle: p.vehicle.or(d.vehicle).unwrap_or(Model::PointMass),
            text: p.text.clone(),
            criterion: None,
            choose: None,
        };
        if let Some(c) = &p.choose {
            return Err(self.err(
                c.span(),
                format!("practice '{}' has a choose table", block.name),
                "watch-and-choose trials are for a condition's blocks ([conditions.blocks.choose]); \
                 practice is driven",
            ));
        }
        if let Some(c) = &p.criterion {
            block.criterion = Some(self.criterion(c, &block, session)?);
        }
        Ok(block)
    }

    fn condition(
        &self,
        c: &RawCondition,
        cname: String,
        d: &Inherited,
        surveys: &[SurveySpec],
        names: &mut BTreeSet<String>,
    ) -> V<Condition> {
        self.at_most(&c.blocks, limits::LIST, "blocks in a condition")?;
        if c.blocks.get_ref().is_empty() {
            return Err(self.err(
                c.blocks.span(),
                format!("condition '{cname}' has no blocks"),
                "add a [[conditions.blocks]] table after the condition",
            ));
        }
        let survey = c
            .survey
            .as_ref()
            .map(|s| {
                surveys
                    .iter()
                    .position(|x| &x.name == s.get_ref())
                    .ok_or_else(|| {
                        let known: Vec<&str> = surveys.iter().map(|x| x.name.as_str()).collect();
                        self.err(
                            s.span(),
                            format!(
                                "condition '{cname}' asks for survey '{}', which is not defined",
                                s.get_ref()
                            ),
                            if known.is_empty() {
                                "define it in a [[surveys]] table, or remove `survey`".to_string()
                            } else {
                                format!("use one of: {}", known.join(", "))
                            },
                        )
                    })
            })
            .transpose()?;
        let blocks = c
            .blocks
            .get_ref()
            .iter()
            .map(|b| self.block(b, c, &cname, d, names))
            .collect::<V<Vec<_>>>()?;
        Ok(Condition {
            label: c.label.clone().filter(|l| !l.trim().is_empty()),
            name: cname,
            blocks,
            survey,
            text: c.text.clone(),
        })
    }

    fn block(
        &self,
        b: &RawBlock,
        c: &RawCondition,
        cname: &str,
        d: &Inherited,
        names: &mut BTreeSet<String>,
    ) -> V<Block> {
        let name = self.unique_block_name(&b.name, names)?;
        let scene = self.scene(&b.scene)?;
        let n = *b.trials.get_ref();
        if n < 1 {
            return Err(self.err(
                b.trials.span(),
                format!("block '{name}' has trials = {n}"),
                "a block needs at least 1 trial; remove the block if it should not run",
            ));
        }
        if n > limits::TRIALS {
            return Err(self.err(
                b.trials.span(),
                format!(
                    "block '{name}' has trials = {n}, more than {}",
                    limits::TRIALS
                ),
                format!(
                    "use 1 to {} trials per block; split a longer block in two",
                    limits::TRIALS
                ),
            ));
        }
        let dt = self.dt(b.dt.as_ref().or(d.dt))?;
        let planner_name = b.planner.as_ref().or(c.planner.as_ref()).ok_or_else(|| {
            self.err(
                b.name.span(),
                format!("block '{name}' has no planner"),
                "set planner = \"...\" on the condition or the block",
            )
        })?;
        let params = b.planner_params.as_ref().unwrap_or(&c.planner_params);
        let mut block = Block {
            name,
            condition: cname.to_string(),
            scene,
            trials: n as usize,
            steps: self.steps(b.steps.as_ref().or(d.steps), dt)?,
            dt,
            planner: Some(self.planner(planner_name, params)?),
            planning_period: self.count(
                b.planning_period.as_ref().or(d.planning_period),
                DEFAULT_PLANNING_PERIOD as i64,
                limits::PLANNING_PERIOD,
                "planning_period",
                "planning_period is in ticks: use 1 or more (2 ticks = 0.1 s at dt 0.05)",
            )?,
            reward: self.reward(b.reward.as_ref().or(d.reward))?,
            score_display: b.score_display.or(d.score_display).unwrap_or(true),
            jitter: b.jitter.or(d.jitter).unwrap_or(true),
            vehicle: b.vehicle.or(d.vehicle).unwrap_or(Model::PointMass),
            text: b.text.clone(),
            criterion: None,
            choose: None,
        };
        if let Some(c) = &b.choose {
            block.choose = Some(self.choose(c, &block)?);
        }
        Ok(block)
    }
}
