//! Checking a form's questions (a survey's `[[surveys.items]]`, the demographics form's
//! `[[demographics.fields]]`): each type's fields, limits and defaults, and the NASA-TLX block
//! expanded into its items (`study::tlx`). Every refusal names the question, its line and a fix.

use super::checks::{V, Validator};
use super::raw::{ItemType, RawItem};
use super::types::*;
use std::collections::BTreeSet;
use toml::Spanned;

/// Which form the questions belong to: defaults differ (a demographics text field is one line
/// of at most 200 characters, as it was before the types; a survey's is a multi-line box), and
/// the TLX block belongs only in surveys.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Form {
    Survey,
    Demographics,
    /// The screening form: as the demographics form, and its questions may have a `correct`.
    Screening,
}

impl Validator<'_> {
    /// The questions of form `name`, with the TLX blocks among them.
    pub(super) fn questions(
        &self,
        raw: &Spanned<Vec<RawItem>>,
        name: &str,
        form: Form,
    ) -> V<(Vec<SurveyItem>, Vec<TlxBlock>)> {
        let mut ids = BTreeSet::new();
        let mut items = Vec::new();
        let mut tlx = Vec::new();
        for i in raw.get_ref() {
            let kind = self.item_type(i, name, form)?;
            let fix = match form {
                Form::Survey => format!("give every item of {name} its own id"),
                Form::Demographics | Form::Screening => {
                    "give every question its own id".to_string()
                }
            };
            if kind == ItemType::Tlx {
                let id = self.identifier(&i.id, "TLX id")?;
                self.only(i, &["weights", "optional"], "tlx")?;
                let weights = i.weights.unwrap_or(false);
                for item in crate::study::tlx::items(&id, weights, i.optional) {
                    let at = Spanned::new(i.id.span(), item.id.clone());
                    self.unique_identifier(&at, "survey item id", &mut ids, &fix)?;
                    items.push(item);
                }
                tlx.push(TlxBlock { id, weights });
                continue;
            }
            let what = match form {
                Form::Survey => "survey item id",
                Form::Demographics => "demographics field id",
                Form::Screening => "screening question id",
            };
            let id = self.unique_identifier(&i.id, what, &mut ids, &fix)?;
            if i.text.trim().is_empty() {
                return Err(self.err(
                    i.id.span(),
                    format!("question '{id}' of {name} has no text"),
                    "add text = \"...\" (what the participant reads)",
                ));
            }
            let chars = i.text.chars().count();
            if chars > limits::QUESTION_CHARS {
                return Err(self.err(
                    i.id.span(),
                    format!("question '{id}' of {name} has a text of {chars} characters"),
                    format!(
                        "keep a question's text to at most {} characters; put longer material in \
                         an [[instructions]] screen before the form",
                        limits::QUESTION_CHARS
                    ),
                ));
            }
            let field_kind = self.kind(i, &id, kind, form)?;
            if form != Form::Screening {
                self.correct_value(i, &id, &field_kind, form)?;
            }
            let ends = matches!(kind, ItemType::Likert | ItemType::Slider);
            items.push(SurveyItem {
                short: i.short.clone().filter(|s| !s.trim().is_empty()),
                text: i.text.clone(),
                left: if ends {
                    self.end(i, &id, &i.left, "left")?
                } else {
                    String::new()
                },
                right: if ends {
                    self.end(i, &id, &i.right, "right")?
                } else {
                    String::new()
                },
                optional: i.optional,
                kind: field_kind,
                correct: None,
                id,
            });
            if form == Form::Screening {
                let last = items.last_mut().expect("just pushed");
                last.correct = self.correct(i, last)?;
            }
        }
        Ok((items, tlx))
    }

    fn item_type(&self, i: &RawItem, name: &str, form: Form) -> V<ItemType> {
        let kind = match (&i.kind, form) {
            (Some(k), _) => *k.get_ref(),
            (None, Form::Survey) => ItemType::Likert,
            (None, Form::Demographics | Form::Screening) => {
                return Err(self.err(
                    i.id.span(),
                    format!("field '{}' of {name} has no kind", i.id.get_ref()),
                    "add kind = \"number\", \"choice\", \"multi\", \"text\", \"likert\" or \
                     \"slider\"",
                ));
            }
        };
        if kind == ItemType::Tlx && form != Form::Survey {
            return Err(self.err(
                i.kind.as_ref().map_or(i.id.span(), |k| k.span()),
                format!("the NASA-TLX block belongs in a survey, not {name}"),
                "move it to a [[surveys]] table asked after a condition",
            ));
        }
        Ok(kind)
    }

    fn end(&self, i: &RawItem, id: &str, v: &Option<String>, which: &str) -> V<String> {
        match v {
            Some(s) if !s.trim().is_empty() => Ok(s.clone()),
            _ => Err(self.err(
                i.id.span(),
                format!("question '{id}' has no {which} label"),
                format!(
                    "add {which} = \"...\" (the label of the {} end of the scale)",
                    if which == "left" { "low" } else { "high" }
                ),
            )),
        }
    }

    /// Refuses the fields type `kind` does not use (a `step` on a choice is a mistake that
    /// would otherwise pass unnoticed).
    fn only(&self, i: &RawItem, allowed: &[&str], kind: &str) -> V<()> {
        let set: [(&str, bool); 14] = [
            ("left", i.left.is_some()),
            ("right", i.right.is_some()),
            ("scale", i.scale.is_some()),
            ("min", i.min.is_some()),
            ("max", i.max.is_some()),
            ("step", i.step.is_some()),
            ("options", i.options.is_some()),
            ("min_choices", i.min_choices.is_some()),
            ("max_choices", i.max_choices.is_some()),
            ("exclusive", i.exclusive.is_some()),
            ("multiline", i.multiline.is_some()),
            ("min_chars", i.min_chars.is_some()),
            ("max_chars", i.max_chars.is_some()),
            ("weights", i.weights.is_some()),
        ];
        if let Some((field, _)) = set.iter().find(|(f, on)| *on && !allowed.contains(f)) {
            return Err(self.err(
                i.id.span(),
                format!(
                    "question '{}' is of type {kind}, which takes no `{field}`",
                    i.id.get_ref()
                ),
                format!(
                    "remove `{field}`, or change the type (docs/protocols.md lists each type's \
                     fields; {kind} takes: {})",
                    allowed.join(", ")
                ),
            ));
        }
        Ok(())
    }

    fn kind(&self, i: &RawItem, id: &str, kind: ItemType, form: Form) -> V<FieldKind> {
        Ok(match kind {
            ItemType::Likert => {
                self.only(i, &["left", "right", "scale"], "likert")?;
                let scale = match &i.scale {
                    Some(s) => Some(self.likert_scale(s, id)?),
                    None if form != Form::Survey => Some(7),
                    None => None,
                };
                FieldKind::Likert { scale }
            }
            ItemType::Choice => {
                self.only(i, &["options"], "choice")?;
                FieldKind::Choice {
                    options: self.options(i, id, false)?,
                }
            }
            ItemType::Multi => {
                self.only(
                    i,
                    &["options", "min_choices", "max_choices", "exclusive"],
                    "multi",
                )?;
                let options = self.options(i, id, true)?;
                let n = options.len() as i64;
                let min = i.min_choices.as_ref().map_or(1, |v| *v.get_ref());
                let max = i.max_choices.as_ref().map_or(n, |v| *v.get_ref());
                if !(1 <= min && min <= max && max <= n) {
                    return Err(self.err(
                        i.min_choices
                            .as_ref()
                            .or(i.max_choices.as_ref())
                            .map_or(i.id.span(), |v| v.span()),
                        format!(
                            "question '{id}': min_choices {min} and max_choices {max} do not fit \
                             its {n} options"
                        ),
                        format!("use 1 <= min_choices <= max_choices <= {n}"),
                    ));
                }
                let exclusive = self.exclusive(i, id, &options, min)?;
                FieldKind::Multi {
                    options,
                    min: min as usize,
                    max: max as usize,
                    exclusive,
                }
            }
            ItemType::Text => {
                self.only(i, &["multiline", "min_chars", "max_chars"], "text")?;
                let (multiline, max) = match form {
                    Form::Survey => (true, 1000),
                    Form::Demographics | Form::Screening => (false, 200),
                };
                let lim = limits::TEXT_CHARS as i64;
                let min_chars = i.min_chars.as_ref().map_or(0, |v| *v.get_ref());
                let max_chars = i.max_chars.as_ref().map_or(max, |v| *v.get_ref());
                if !(0 <= min_chars && min_chars <= max_chars && 1 <= max_chars && max_chars <= lim)
                {
                    return Err(self.err(
                        i.min_chars
                            .as_ref()
                            .or(i.max_chars.as_ref())
                            .map_or(i.id.span(), |v| v.span()),
                        format!(
                            "question '{id}': min_chars {min_chars} and max_chars {max_chars} are \
                             not a range of lengths"
                        ),
                        format!("use 0 <= min_chars <= max_chars, max_chars from 1 to {lim}"),
                    ));
                }
                FieldKind::FreeText {
                    multiline: i.multiline.unwrap_or(multiline),
                    min_chars: min_chars as usize,
                    max_chars: max_chars as usize,
                }
            }
            ItemType::Number => {
                self.only(i, &["min", "max"], "number")?;
                let (min, max) = self.range(i, id, 0.0, 150.0)?;
                FieldKind::Number { min, max }
            }
            ItemType::Slider => {
                self.only(i, &["left", "right", "min", "max", "step"], "slider")?;
                let (min, max) = self.range(i, id, 0.0, 100.0)?;
                let step = i.step.as_ref().map_or(1.0, |v| *v.get_ref());
                let positions = (max - min) / step;
                let whole = (positions - positions.round()).abs() < 1e-9;
                if !(step.is_finite()
                    && step > 0.0
                    && max > min
                    && whole
                    && positions <= limits::SLIDER_STEPS)
                {
                    return Err(self.err(
                        i.step.as_ref().map_or(i.id.span(), |v| v.span()),
                        format!(
                            "slider '{id}': step {step} does not divide {min} to {max} into at \
                             most {} whole steps",
                            limits::SLIDER_STEPS
                        ),
                        "use min < max and a step that divides max - min, e.g. 0 to 100 in \
                         steps of 1 (or 5, as the NASA-TLX)",
                    ));
                }
                FieldKind::Slider { min, max, step }
            }
            ItemType::Tlx => unreachable!("expanded by the caller"),
        })
    }

    /// A screening question's `correct`, as surveys.csv would log that answer; refused
    /// outside the screening form, and where it is not an answer the form accepts (one a
    /// participant could not give would screen everyone out).
    fn correct(&self, i: &RawItem, item: &SurveyItem) -> V<Option<String>> {
        let Some(answer) = self.correct_value(i, &item.id, &item.kind, Form::Screening)? else {
            return Ok(None);
        };
        if let Err(why) = crate::study::survey::check_answer(item, 7, &answer) {
            let span = i.correct.as_ref().map_or(i.id.span(), |c| c.span());
            return Err(self.err(
                span,
                format!(
                    "question '{}': correct = {:?} is not an answer a participant can give ({why})",
                    item.id,
                    short(&answer)
                ),
                "change `correct`, or the question's limits (max_chars, exclusive, \
                 min_choices/max_choices), so that the right answer can be given",
            ));
        }
        Ok(Some(answer))
    }

    fn correct_value(
        &self,
        i: &RawItem,
        id: &str,
        kind: &FieldKind,
        form: Form,
    ) -> V<Option<String>> {
        let Some(c) = &i.correct else {
            return Ok(None);
        };
        if form != Form::Screening {
            return Err(self.err(
                c.span(),
                format!("question '{id}' has a correct answer, but only screening questions do"),
                "move the question to [[screening.questions]] (asked after the instructions), \
                 or remove `correct`",
            ));
        }
        let bad = |what: String| -> V<Option<String>> {
            Err(self.err(
                c.span(),
                format!(
                    "question '{id}': correct = {} {what}",
                    short(&c.get_ref().to_string())
                ),
                match kind {
                    FieldKind::Choice { options } => {
                        format!("use one of its options, e.g. correct = {:?}", options[0])
                    }
                    FieldKind::Multi { options, .. } => format!(
                        "list the options that make the right answer, e.g. correct = [{:?}]",
                        options[0]
                    ),
                    FieldKind::Number { min, max } => {
                        format!("use a number from {min} to {max}")
                    }
                    _ => "write the expected text, e.g. correct = \"yield\"".into(),
                },
            ))
        };
        let text = |v: &toml::Value| v.as_str().map(|s| s.trim().to_string());
        match (kind, c.get_ref()) {
            (FieldKind::Choice { options }, v) => match text(v) {
                Some(s) if options.contains(&s) => Ok(Some(s)),
                _ => bad("is not one of its options".into()),
            },
            (
                FieldKind::Multi {
                    options, min, max, ..
                },
                v,
            ) => {
                let listed: Option<Vec<String>> = match v {
                    toml::Value::Array(a) => a.iter().map(text).collect(),
                    other => text(other).map(|s| vec![s]),
                };
                let Some(listed) = listed else {
                    return bad("is not a list of its options".into());
                };
                if listed.iter().any(|x| !options.contains(x))
                    || !(*min..=*max).contains(&listed.len())
                {
                    return bad(format!("is not {min} to {max} of its options"));
                }
                let chosen: Vec<&str> = options
                    .iter()
                    .filter(|o| listed.contains(o))
                    .map(String::as_str)
                    .collect();
                Ok(Some(chosen.join(&MULTI_SEPARATOR.to_string())))
            }
            (FieldKind::Number { min, max }, v) => {
                let x = v.as_float().or(v.as_integer().map(|n| n as f64));
                match x {
                    Some(x) if x.is_finite() && *min <= x && x <= *max => Ok(Some(x.to_string())),
                    _ => bad(format!("is not a number from {min} to {max}")),
                }
            }
            (FieldKind::Text | FieldKind::FreeText { .. }, v) => match text(v) {
                Some(s) if !s.is_empty() => Ok(Some(s)),
                _ => bad("is not a text".into()),
            },
            (FieldKind::Likert { .. } | FieldKind::Slider { .. }, v) => Err(self.err(
                c.span(),
                format!(
                    "question '{id}': correct = {v} is on a {} question, which has no right answer",
                    kind.name()
                ),
                "make it type = \"choice\" with the answers as options, or remove `correct`",
            )),
        }
    }

    fn likert_scale(&self, s: &Spanned<i64>, id: &str) -> V<u8> {
        let scale = *s.get_ref();
        if !(2..=11).contains(&scale) {
            return Err(self.err(
                s.span(),
                format!("question '{id}': scale = {scale} is not a Likert scale"),
                "use scale = 7 (the paper's 1-to-7 items), or 2 to 11 points",
            ));
        }
        Ok(scale as u8)
    }

    /// A number question's or slider's `min` and `max`.
    fn range(&self, i: &RawItem, id: &str, min: f64, max: f64) -> V<(f64, f64)> {
        let min = i.min.as_ref().map_or(min, |v| *v.get_ref());
        let max = i.max.as_ref().map_or(max, |v| *v.get_ref());
        let lim = limits::NUMBER;
        let bounded = |x: f64| x.is_finite() && x.abs() <= lim;
        if !(bounded(min) && bounded(max) && min <= max) {
            return Err(self.err(
                i.min
                    .as_ref()
                    .or(i.max.as_ref())
                    .map_or(i.id.span(), |v| v.span()),
                format!("question '{id}': min {min} and max {max} are not a range"),
                format!("set min <= max, both from -{lim} to {lim}"),
            ));
        }
        Ok((min, max))
    }

    /// The options of a choice (2 to [`limits::LIST`], distinct, none empty); a multi's may not
    /// hold the separator its answers are logged with.
    /// A multi question's `exclusive` options: each one of its options, and only where one
    /// choice may be the whole answer (`min_choices` 1).
    fn exclusive(&self, i: &RawItem, id: &str, options: &[String], min: i64) -> V<Vec<String>> {
        let Some(ex) = &i.exclusive else {
            return Ok(Vec::new());
        };
        let list: Vec<String> = ex.get_ref().iter().map(|s| s.trim().to_string()).collect();
        if let Some(bad) = list.iter().find(|x| !options.contains(x)) {
            return Err(self.err(
                ex.span(),
                format!("question '{id}': exclusive option '{bad}' is not one of its options"),
                format!(
                    "list options of this question that stand alone, e.g. exclusive = [\"{}\"]",
                    options.last().map_or("None of these", String::as_str)
                ),
            ));
        }
        if !list.is_empty() && min != 1 {
            return Err(self.err(
                ex.span(),
                format!(
                    "question '{id}': an exclusive option is a whole answer, but min_choices is \
                     {min}"
                ),
                "remove min_choices (or set it to 1), or remove exclusive".to_string(),
            ));
        }
        Ok(list)
    }

    fn options(&self, i: &RawItem, id: &str, multi: bool) -> V<Vec<String>> {
        let span = i.options.as_ref().map_or(i.id.span(), |o| o.span());
        let options: Vec<String> = i
            .options
            .as_ref()
            .map(|o| o.get_ref().iter().map(|s| s.trim().to_string()).collect())
            .unwrap_or_default();
        let distinct: BTreeSet<&String> = options.iter().collect();
        let why = if options.len() < 2 {
            Some("needs at least two options".to_string())
        } else if options.len() > limits::LIST {
            Some(format!("has more than {} options", limits::LIST))
        } else if options.iter().any(String::is_empty) || distinct.len() < options.len() {
            Some("has an empty or repeated option".to_string())
        } else if multi && options.iter().any(|o| o.contains(MULTI_SEPARATOR)) {
            Some(format!(
                "has an option with '{MULTI_SEPARATOR}', which separates a multi answer's \
                 choices in surveys.csv"
            ))
        } else {
            None
        };
        match why {
            Some(why) => Err(self.err(
                span,
                format!("question '{id}' {why}"),
                format!(
                    "write options = [\"...\", \"...\"]: 2 to {} different, non-empty labels",
                    limits::LIST
                ),
            )),
            None => Ok(options),
        }
    }
}

/// A value as an error shows it: at most 60 characters, then how long it was (a correct answer
/// may be a paragraph).
fn short(value: &str) -> String {
    let n = value.chars().count();
    match n > 60 {
        true => format!(
            "{}...({n} characters)",
            value.chars().take(40).collect::<String>()
        ),
        false => value.to_string(),
    }
}
