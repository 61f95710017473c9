//! The launcher screen as data: which protocol, which participant, whether the input device
//! works, and whether that participant has a session to resume (or has finished the study).
//! It reads the protocol folder and the output folder; the session itself starts from the
//! [`NewSession`] it gives.

use super::counterbalance::validate_participant_id;
use super::protocol;
use super::session::NewSession;
use std::path::{Path, PathBuf};

/// The launcher screen as data: which protocol, which participant, whether the input device
/// works, and whether there is an unfinished session to resume.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LauncherForm {
    pub protocols: Vec<PathBuf>,
    /// Where `protocols` were looked for (shown when none were found).
    pub protocol_dir: PathBuf,
    pub selected: usize,
    pub participant: String,
    pub out_root: PathBuf,
    /// Set by the front end after its device check.
    pub input_ok: bool,
    pub error: Option<String>,
    /// The unfinished session found for this participant, if any (offer "resume").
    pub resumable: Option<PathBuf>,
    /// A completed session of this participant and study, if any: a new one needs
    /// `repeat_confirmed` (the operator's explicit "start a second session").
    pub completed: Option<PathBuf>,
    pub repeat_confirmed: bool,
    /// The selected protocol's title and length, or why it cannot be loaded.
    pub about: Option<Result<(String, super::estimate::Estimate), String>>,
}

impl LauncherForm {
    /// Lists the protocols in `dir`, with `default` (e.g. demo.toml) selected if present.
    pub fn new(dir: &Path, default: &str, out_root: &Path) -> Self {
        let mut protocols: Vec<PathBuf> = std::fs::read_dir(dir)
            .map(|rd| {
                rd.flatten()
                    .map(|e| e.path())
                    .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                    .collect()
            })
            .unwrap_or_default();
        protocols.sort();
        let selected = protocols
            .iter()
            .position(|p| p.file_name().is_some_and(|n| n == default))
            .unwrap_or(0);
        let mut form = LauncherForm {
            protocols,
            selected,
            protocol_dir: dir.to_path_buf(),
            out_root: out_root.to_path_buf(),
            ..Default::default()
        };
        form.set_participant("");
        form
    }

    /// Updates the participant ID and looks for an unfinished session of theirs.
    pub fn set_participant(&mut self, id: &str) {
        self.participant = id.trim().to_string();
        self.resumable = None;
        self.completed = None;
        self.repeat_confirmed = false;
        self.error = validate_participant_id(&self.participant).err();
        let study = self.protocols.get(self.selected).map(|p| protocol::load(p));
        self.about = study.as_ref().map(|r| match r {
            Ok(s) => Ok((s.title.clone(), super::estimate::estimate(s))),
            Err(e) => Err(format!("{e:#}")),
        });
        if self.error.is_none()
            && let Some(Ok(study)) = study
        {
            let (out, id) = (&self.out_root, &self.participant);
            self.resumable = super::resume::find_unfinished(out, &study.name, id);
            self.completed = super::resume::find_completed(out, &study.name, id);
        }
    }

    /// The protocol to start, once everything is in order.
    pub fn start(&mut self) -> Result<NewSession, String> {
        validate_participant_id(&self.participant)?;
        if !self.input_ok {
            return Err("no working input device: connect the wheel or choose the keyboard".into());
        }
        let p = self
            .protocols
            .get(self.selected)
            .ok_or("no protocol selected: put .toml protocols in study_protocols/")?;
        protocol::load(p).map_err(|e| e.to_string())?;
        if let Some(done) = self.completed.as_ref().filter(|_| !self.repeat_confirmed) {
            return Err(format!(
                "participant {} {} this study ({}); confirm to start a second session",
                self.participant,
                super::resume::ended_as(done),
                done.display()
            ));
        }
        Ok(NewSession {
            out_root: self.out_root.clone(),
            protocol_path: p.clone(),
            participant: self.participant.clone(),
            new_session: self.repeat_confirmed,
            ..Default::default()
        })
    }
}
