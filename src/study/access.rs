//! Who may read a study's files. Study data is personal data (demographics, free text, behaviour
//! tied to an ID): on a shared lab computer it must be readable by the study team only, whatever
//! the account's umask. So the folders the program creates for a study are 0700 and every file it
//! writes in them 0600, or 0750 and 0640 for a lab that shares an account group
//! (`[session] permissions = "group"`). A session folder's own mode says which applies to the
//! files written in it later (on resume, by repair), so nothing needs to remember it.
//!
//! Modes are set explicitly after creating (not left to the umask, which only ever removes
//! bits). Elsewhere than Unix every call here does nothing.

use serde::{Deserialize, Serialize};
use std::io;
use std::path::Path;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Access {
    /// The account only: folders 0700, files 0600.
    #[default]
    Private,
    /// The account and its group may read: folders 0750, files 0640.
    Group,
}

impl Access {
    pub fn is_private(&self) -> bool {
        *self == Access::Private
    }

    pub fn dir_mode(self) -> u32 {
        match self {
            Access::Private => 0o700,
            Access::Group => 0o750,
        }
    }

    pub fn file_mode(self) -> u32 {
        match self {
            Access::Private => 0o600,
            Access::Group => 0o640,
        }
    }

    /// The access of an existing folder: group when its group may read it (sessions of versions
    /// before modes were set are mostly 0755: their new files get 0640).
    pub fn of_dir(dir: &Path) -> Access {
        match mode(dir) {
            Some(m) if m & 0o040 != 0 => Access::Group,
            _ => Access::Private,
        }
    }

    /// Creates `dir` and the missing folders above it, each with this access.
    pub fn create_dir_all(self, dir: &Path) -> io::Result<()> {
        let mut missing = Vec::new();
        let mut d = Some(dir);
        while let Some(p) = d.filter(|p| !p.as_os_str().is_empty() && !p.exists()) {
            missing.push(p.to_path_buf());
            d = p.parent();
        }
        std::fs::create_dir_all(dir)?;
        for p in missing.iter().rev() {
            set_mode(p, self.dir_mode())?;
        }
        Ok(())
    }

    /// Gives the file at `path` this access.
    pub fn set_file(self, path: &Path) -> io::Result<()> {
        set_mode(path, self.file_mode())
    }

    /// Gives `dir` this access, and everything below it (folders and files): for an output
    /// folder written by another library (analyze's plots).
    pub fn set_tree(self, dir: &Path) -> io::Result<()> {
        set_mode(dir, self.dir_mode())?;
        for e in std::fs::read_dir(dir)? {
            let e = e?;
            match e.file_type()?.is_dir() {
                true => self.set_tree(&e.path())?,
                false => self.set_file(&e.path())?,
            }
        }
        Ok(())
    }
}

#[cfg(unix)]
fn set_mode(path: &Path, mode: u32) -> io::Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode))
}

#[cfg(not(unix))]
fn set_mode(_path: &Path, _mode: u32) -> io::Result<()> {
    Ok(())
}

#[cfg(unix)]
fn mode(path: &Path) -> Option<u32> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::metadata(path).ok().map(|m| m.permissions().mode())
}

#[cfg(not(unix))]
fn mode(_path: &Path) -> Option<u32> {
    None
}
