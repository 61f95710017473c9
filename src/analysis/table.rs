//! Loads the tidy CSVs `analyze` reads: a study's `trials.csv` and `surveys.csv` (one session, a
//! participant or a whole study folder, searched recursively) or a `simulate` run's
//! `interactions.csv`, into one long table of observations.
//!
//! Both sources map onto the same columns: subject = participant | human, condition =
//! condition | method, index = trial_in_block | interaction. Unknown columns are ignored; only
//! `status = completed` trials count.

use super::questions::{ChoiceAnswer, Class, Forms, TextAnswer, TlxAnswers, TlxObservation};
use crate::study::protocol::MULTI_SEPARATOR;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The measures `analyze` knows, with the labels plots and reports use. A file may carry any
/// subset; columns not listed here are ignored.
pub const MEASURES: &[(&str, &str)] = &[
    ("lane_progress", "Lane progress"),
    ("collisions", "Collisions"),
    ("robot_reward", "Robot reward"),
    ("human_score", "Human score"),
    ("min_distance", "Minimum distance"),
    ("off_road_ticks", "Off-road ticks"),
    ("planner_overruns", "Planner overruns"),
    // The robot got in front of the human (merged ahead, crossed or entered the ring first):
    // how often the robot's influence worked, as a rate.
    ("robot_first", "Robot went first"),
    ("success", "Success rate"),
    // Watch-and-choose trials (the paper's online arm): the participant chose to pass rather
    // than yield, as a rate.
    ("chose_pass", "Chose to pass"),
    ("belief_true_phi", "Belief in the true phi"),
];

/// The human-readable label of a measure column.
pub fn measure_label(measure: &str) -> &str {
    MEASURES
        .iter()
        .find(|(m, _)| *m == measure)
        .map_or(measure, |(_, label)| label)
}

/// Where the data came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// Study sessions (`trials.csv`, `surveys.csv`).
    Study,
    /// A `simulate` run (`interactions.csv`).
    Simulation,
}

/// One trial / interaction of one subject.
#[derive(Debug, Clone, PartialEq)]
pub struct Observation {
    pub subject: String,
    pub condition: String,
    pub environment: String,
    /// Trial within its block (study) or interaction number (simulation).
    pub index: i64,
    /// Where the condition came in the participant's order (study sessions'
    /// `condition_position`, 1-based), for the order check.
    pub position: Option<i64>,
    /// Where the block came in its condition (`block_position`, 1-based), for the block-order
    /// check.
    pub block_position: Option<i64>,
    /// Measure column -> value; a blank cell leaves the measure out.
    pub measures: BTreeMap<String, f64>,
}

/// One answered Likert item.
#[derive(Debug, Clone, PartialEq)]
pub struct LikertResponse {
    pub subject: String,
    pub condition: String,
    pub item: String,
    pub response: f64,
}

/// One answer of the demographics form (surveys.csv rows of block `demographics`).
#[derive(Debug, Clone, PartialEq)]
pub struct Demographic {
    pub subject: String,
    pub item: String,
    pub response: String,
    /// A several-of-several field: its options are counted one by one.
    pub multi: bool,
}

#[derive(Debug, Clone)]
pub struct Dataset {
    pub kind: SourceKind,
    /// The files read, sorted.
    pub files: Vec<PathBuf>,
    pub observations: Vec<Observation>,
    pub likert: Vec<LikertResponse>,
    /// Slider and number answers (analysed as the Likert items are, on their own scale).
    pub numeric: Vec<LikertResponse>,
    /// Choice and multi answers (counted, not averaged).
    pub choices: Vec<ChoiceAnswer>,
    /// Free-text answers (exported for coding, never averaged).
    pub texts: Vec<TextAnswer>,
    /// Scored NASA-TLX forms, and the forms that could not be scored (a rating missing).
    pub tlx: Vec<TlxObservation>,
    pub tlx_unscored: usize,
    /// Answers to the demographics form: text as well as numbers, so never Likert data.
    pub demographics: Vec<Demographic>,
    /// Rows left out by design (aborted and interrupted trials, blank Likert answers).
    pub skipped_rows: usize,
    /// Bad rows (a truncated line, a measure that is not a finite number) left out because the
    /// researcher asked to (`--skip-bad-rows`); without it the first one is an error.
    pub bad_rows: Vec<BadRow>,
    /// Per measure, the completed rows whose cell was blank in a file where other rows have a
    /// value (a missing value, left out of that measure's averages and tests; a measure blank in
    /// every row of a file is one its source does not have, e.g. lane progress in simulation 2).
    pub missing_values: BTreeMap<String, usize>,
    /// Study sessions: which were read and which left out ([`super::sources`]).
    pub sources: super::sources::Sources,
    /// The session folders read (study sessions), for the files beside trials.csv.
    pub session_dirs: Vec<(PathBuf, String)>,
}

/// A row `analyze` could not use, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BadRow {
    pub file: String,
    pub line: usize,
    pub reason: String,
}

/// What to do with a bad row: fail (the default), or note it and go on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BadRows {
    #[default]
    Fail,
    Skip,
}

/// Either the error for the first bad row, or the row noted in `bad`.
fn bad_row(
    policy: BadRows,
    bad: &mut Vec<BadRow>,
    file: &Path,
    line: usize,
    reason: String,
) -> Result<()> {
    if policy == BadRows::Fail {
        bail!(
            "{} line {line}: {reason}\n  fix: repair or restore the file (a session's files can be \
             checked with `influence-sim replay SESSION_DIR`); or pass --skip-bad-rows to leave \
             such rows out knowingly (the report lists each one)",
            file.display()
        );
    }
    bad.push(BadRow {
        file: file.display().to_string(),
        line,
        reason,
    });
    Ok(())
}

/// Reads every `trials.csv` (and the `surveys.csv` beside it) under `dir`, or failing that every
/// `interactions.csv`.
pub fn load(dir: &Path) -> Result<Dataset> {
    load_with(dir, BadRows::Fail, &super::sources::Selection::default())
}

/// [`load`], with a choice of what a bad row does and of the sessions ([`super::sources`]).
pub fn load_with(
    dir: &Path,
    policy: BadRows,
    selection: &super::sources::Selection,
) -> Result<Dataset> {
    if !dir.is_dir() {
        bail!(
            "{} is not a folder: pass a session, participant or study folder, or a `simulate` \
             output folder",
            dir.display()
        );
    }
    let trials = find_files(dir, "trials.csv")?;
    let (kind, chosen, sources) = if trials.is_empty() {
        let files = find_files(dir, "interactions.csv")?;
        let chosen = files
            .into_iter()
            .map(|trials| super::sources::Chosen {
                trials,
                subject_prefix: String::new(),
            })
            .collect();
        (SourceKind::Simulation, chosen, Default::default())
    } else {
        let (chosen, sources) = super::sources::choose(&trials, selection)?;
        (SourceKind::Study, chosen, sources)
    };
    if chosen.is_empty() {
        bail!(
            "no trials.csv or interactions.csv under {}: pass a session, participant or study \
             folder (data/<study>/...), or the folder `influence-sim simulate` wrote",
            dir.display()
        );
    }
    let mut data = Dataset {
        kind,
        files: Vec::new(),
        observations: Vec::new(),
        likert: Vec::new(),
        numeric: Vec::new(),
        choices: Vec::new(),
        texts: Vec::new(),
        tlx: Vec::new(),
        tlx_unscored: 0,
        demographics: Vec::new(),
        skipped_rows: 0,
        bad_rows: Vec::new(),
        missing_values: BTreeMap::new(),
        sources,
        session_dirs: Vec::new(),
    };
    for super::sources::Chosen {
        trials: file,
        subject_prefix,
    } in chosen
    {
        let before = data.lengths();
        let (obs, skipped) = read_observations(&file, policy, &mut data.bad_rows)?;
        count_missing(&obs, &mut data.missing_values);
        data.observations.extend(obs);
        data.skipped_rows += skipped;
        let surveys = file.with_file_name("surveys.csv");
        if kind == SourceKind::Study {
            let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
            data.session_dirs.push((dir, subject_prefix.clone()));
        }
        data.files.push(file);
        if kind == SourceKind::Study && surveys.is_file() {
            let skipped = read_surveys(&surveys, policy, &mut data)?;
            data.skipped_rows += skipped;
            data.files.push(surveys);
        }
        if !subject_prefix.is_empty() {
            data.prefix_subjects(before, &subject_prefix);
        }
    }
    if data.observations.is_empty() {
        bail!(
            "the data files under {} hold no completed trials to analyse",
            dir.display()
        );
    }
    Ok(data)
}

impl Dataset {
    /// How many rows of each kind have been read so far.
    fn lengths(&self) -> [usize; 7] {
        [
            self.observations.len(),
            self.likert.len(),
            self.numeric.len(),
            self.choices.len(),
            self.texts.len(),
            self.tlx.len(),
            self.demographics.len(),
        ]
    }

    /// Prefixes the subjects of the rows read since `before` (pooled studies keep their
    /// participants apart: `study/P01`).
    fn prefix_subjects(&mut self, before: [usize; 7], prefix: &str) {
        let fix = |s: &mut String| *s = format!("{prefix}{s}");
        self.observations[before[0]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.subject));
        self.likert[before[1]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.subject));
        self.numeric[before[2]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.subject));
        self.choices[before[3]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.subject));
        self.texts[before[4]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.participant));
        self.tlx[before[5]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.subject));
        self.demographics[before[6]..]
            .iter_mut()
            .for_each(|o| fix(&mut o.subject));
    }
}

/// Adds the blank cells of `obs` (one file's rows) to `missing`, per measure: a blank where the
/// same environment's other rows of the file have a value (simulation 2's Circle rows have no
/// collisions to count, its Driving rows do).
fn count_missing(obs: &[Observation], missing: &mut BTreeMap<String, usize>) {
    let envs: BTreeSet<&str> = obs.iter().map(|o| o.environment.as_str()).collect();
    for env in envs {
        let rows: Vec<&Observation> = obs.iter().filter(|o| o.environment == env).collect();
        for (m, _) in MEASURES {
            let blank = rows.iter().filter(|o| !o.measures.contains_key(*m)).count();
            if blank > 0 && blank < rows.len() {
                *missing.entry(m.to_string()).or_default() += blank;
            }
        }
    }
}

/// Every file called `name` under `dir` (including `dir` itself), sorted, skipping our own
/// `analysis` output folders.
pub(super) fn find_files(dir: &Path, name: &str) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries =
            std::fs::read_dir(&d).with_context(|| format!("cannot list {}", d.display()))?;
        for entry in entries {
            let path = entry?.path();
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != "analysis") {
                    stack.push(path);
                }
            } else if path.file_name().is_some_and(|n| n == name) {
                found.push(path);
            }
        }
    }
    found.sort();
    Ok(found)
}

/// The column index of the first of `names` present in the header.
fn column(headers: &csv::StringRecord, names: &[&str]) -> Option<usize> {
    names
        .iter()
        .find_map(|n| headers.iter().position(|h| h.trim() == *n))
}

fn require(headers: &csv::StringRecord, names: &[&str], file: &Path) -> Result<usize> {
    column(headers, names).with_context(|| {
        format!(
            "{} has no `{}` column (found: {})",
            file.display(),
            names.join("` or `"),
            headers.iter().collect::<Vec<_>>().join(", ")
        )
    })
}

fn reader(file: &Path) -> Result<csv::Reader<std::fs::File>> {
    csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_path(file)
        .with_context(|| format!("cannot open {}", file.display()))
}

/// "nan" written as a value (a blank or NA cell is a missing value; NaN is a broken one).
fn is_nan_text(cell: &str) -> bool {
    cell.trim().eq_ignore_ascii_case("nan")
}

/// A cell for an error message: long values are cut (a 100 kB cell is not echoed whole).
fn short(cell: &str) -> String {
    const MAX: usize = 60;
    if cell.chars().count() <= MAX {
        cell.to_string()
    } else {
        let head: String = cell.chars().take(MAX).collect();
        format!("{head}... ({} characters)", cell.chars().count())
    }
}

/// Parses a numeric cell: numbers, `true`/`false`; blank or NA means missing.
fn parse_value(cell: &str) -> Result<Option<f64>, ()> {
    match cell.to_ascii_lowercase().as_str() {
        "" | "na" | "nan" | "null" => Ok(None),
        "true" => Ok(Some(1.0)),
        "false" => Ok(Some(0.0)),
        s => s.parse::<f64>().map(Some).map_err(|_| ()),
    }
}

fn read_observations(
    file: &Path,
    policy: BadRows,
    bad: &mut Vec<BadRow>,
) -> Result<(Vec<Observation>, usize)> {
    let mut rdr = reader(file)?;
    let headers = rdr.headers()?.clone();
    let subject = require(&headers, &["participant", "human"], file)?;
    let condition = require(&headers, &["condition", "method"], file)?;
    let index = require(&headers, &["trial_in_block", "interaction"], file)?;
    let environment = column(&headers, &["environment"]);
    let position = column(&headers, &["condition_position"]);
    let block_position = column(&headers, &["block_position"]);
    let status = column(&headers, &["status"]);
    let measures: Vec<(String, usize)> = MEASURES
        .iter()
        .filter_map(|(m, _)| column(&headers, &[m]).map(|i| (m.to_string(), i)))
        .collect();
    if measures.is_empty() {
        bail!(
            "{} has none of the measure columns analyze knows ({})",
            file.display(),
            MEASURES.iter().map(|m| m.0).collect::<Vec<_>>().join(", ")
        );
    }
    let mut out = Vec::new();
    let mut skipped = 0;
    'rows: for (row, record) in rdr.records().enumerate() {
        let line = row + 2;
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                bad_row(policy, bad, file, line, format!("unreadable: {e}"))?;
                continue;
            }
        };
        if record.len() != headers.len() {
            let reason = format!(
                "{} fields where the header has {} (a line cut short or edited)",
                record.len(),
                headers.len()
            );
            bad_row(policy, bad, file, line, reason)?;
            continue;
        }
        if status.is_some_and(|s| &record[s] != "completed") {
            skipped += 1;
            continue;
        }
        let Ok(index_value) = record[index].parse::<i64>() else {
            let reason = format!(
                "`{}` is not an integer: {:?}",
                &headers[index],
                short(&record[index])
            );
            bad_row(policy, bad, file, line, reason)?;
            continue;
        };
        let mut values = BTreeMap::new();
        for (name, col) in &measures {
            let cell = &record[*col];
            // A blank cell is a measure this source does not have; NaN or inf is a bad value.
            let v = match parse_value(cell) {
                Ok(v) if !is_nan_text(cell) && v.is_none_or(f64::is_finite) => v,
                _ => {
                    let reason = format!("`{name}` is not a finite number: {:?}", short(cell));
                    bad_row(policy, bad, file, line, reason)?;
                    continue 'rows;
                }
            };
            if let Some(v) = v {
                values.insert(name.clone(), v);
            }
        }
        let env = environment.map_or("all", |e| &record[e]);
        out.push(Observation {
            subject: record[subject].to_string(),
            condition: record[condition].to_string(),
            environment: if env.is_empty() { "all" } else { env }.to_string(),
            index: index_value,
            position: position.and_then(|p| record[p].parse().ok()),
            block_position: block_position.and_then(|p| record[p].parse().ok()),
            measures: values,
        });
    }
    Ok((out, skipped))
}

/// The answers of a surveys.csv, each where its question's type puts it (the session's
/// manifest says the types; without one every survey answer is a Likert rating, as before the
/// types). Returns the rows left out by design (blank answers).
fn read_surveys(file: &Path, policy: BadRows, data: &mut Dataset) -> Result<usize> {
    let mut rdr = reader(file)?;
    let headers = rdr.headers()?.clone();
    let subject = require(&headers, &["participant"], file)?;
    let condition = require(&headers, &["condition"], file)?;
    let item = require(&headers, &["item"], file)?;
    let response = require(&headers, &["response"], file)?;
    let block = headers.iter().position(|h| h == "block");
    let session = headers.iter().position(|h| h == "session");
    let forms = file.parent().map(Forms::of).unwrap_or_default();
    let mut tlx = TlxAnswers::default();
    let mut skipped = 0;
    for (row, record) in rdr.records().enumerate() {
        let line = row + 2;
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                bad_row(
                    policy,
                    &mut data.bad_rows,
                    file,
                    line,
                    format!("unreadable: {e}"),
                )?;
                continue;
            }
        };
        if record.len() != headers.len() {
            let reason = format!(
                "{} fields where the header has {} (a line cut short or edited)",
                record.len(),
                headers.len()
            );
            bad_row(policy, &mut data.bad_rows, file, line, reason)?;
            continue;
        }
        let block = block.map_or("", |b| &record[b]);
        let (subject, condition) = (&record[subject], &record[condition]);
        let (item, cell) = (&record[item], &record[response]);
        if block == crate::study::protocol::SCREENING {
            // Qualifying answers: they decided who took part (a screened-out session is left
            // out whole); they are no condition's measure.
            continue;
        }
        if block == "demographics" {
            data.demographics.push(Demographic {
                subject: subject.to_string(),
                item: item.to_string(),
                response: cell.to_string(),
                multi: forms.class(block, item).0 == Class::Multi,
            });
            continue;
        }
        let (class, tlx_block) = forms.class(block, item);
        if cell.is_empty() && class != Class::Likert && class != Class::Numeric {
            skipped += 1; // an optional question left out
            continue;
        }
        match class {
            Class::Tlx => {
                let session = session.map_or("", |s| &record[s]);
                let key = [subject, session, block, condition, tlx_block.unwrap_or("")];
                tlx.add(key, item, cell);
                continue;
            }
            Class::Choice | Class::Multi => {
                let options = match class {
                    Class::Multi => cell.split(MULTI_SEPARATOR).map(str::to_string).collect(),
                    _ => vec![cell.to_string()],
                };
                data.choices.push(ChoiceAnswer {
                    subject: subject.to_string(),
                    condition: condition.to_string(),
                    item: item.to_string(),
                    options,
                    offered: forms.options(block, item),
                });
                continue;
            }
            Class::Text => {
                data.texts.push(TextAnswer {
                    participant: subject.to_string(),
                    session: session.map_or("", |s| &record[s]).to_string(),
                    block: block.to_string(),
                    condition: condition.to_string(),
                    item: item.to_string(),
                    question: forms.text(block, item),
                    response: cell.to_string(),
                });
                continue;
            }
            Class::Likert | Class::Numeric => {}
        }
        let value = match parse_value(cell) {
            Ok(v) if !is_nan_text(cell) && v.is_none_or(f64::is_finite) => v,
            _ => {
                let reason = format!("response is not a finite number: {:?}", short(cell));
                bad_row(policy, &mut data.bad_rows, file, line, reason)?;
                continue;
            }
        };
        let Some(v) = value else {
            skipped += 1;
            continue;
        };
        let r = LikertResponse {
            subject: subject.to_string(),
            condition: condition.to_string(),
            item: item.to_string(),
            response: v,
        };
        match class {
            Class::Numeric => data.numeric.push(r),
            _ => data.likert.push(r),
        }
    }
    let (scored, unscored) = tlx.score();
    data.tlx.extend(scored);
    data.tlx_unscored += unscored;
    Ok(skipped)
}
