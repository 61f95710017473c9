//! The validator's state (the protocol text and file, for errors with a line) and the checks
//! that both the study's validation (`validate`) and the questions' (`questions`) use.

use super::types::{ProtocolError, line_of};
use std::collections::BTreeSet;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

pub(super) struct Validator<'a> {
    pub(super) text: &'a str,
    pub(super) file: &'a Path,
}

pub(super) type V<T> = Result<T, ProtocolError>;

impl Validator<'_> {
    pub(super) fn err(
        &self,
        span: Range<usize>,
        message: impl Into<String>,
        fix: impl Into<String>,
    ) -> ProtocolError {
        let line = (span != (0..0)).then(|| line_of(self.text, span.start));
        ProtocolError {
            file: self.file.to_path_buf(),
            line,
            message: message.into(),
            fix: fix.into(),
        }
    }

    /// Names become folder names and CSV values: keep them plain.
    pub(super) fn identifier(&self, s: &Spanned<String>, what: &str) -> V<String> {
        let v = s.get_ref();
        let ok = !v.is_empty()
            && v.len() <= 64
            && v.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !ok {
            return Err(self.err(
                s.span(),
                format!("{what} '{v}' is empty or has characters other than letters, digits, '_' and '-'"),
                format!("rename it, e.g. \"{}\"", sanitize(v)),
            ));
        }
        Ok(v.clone())
    }

    /// A valid identifier (see [`Self::identifier`]) not yet in `seen`, which it joins; a
    /// repeated one is an error at its own line, since it would make two rows of the data files
    /// indistinguishable.
    pub(super) fn unique_identifier(
        &self,
        s: &Spanned<String>,
        what: &str,
        seen: &mut BTreeSet<String>,
        fix: &str,
    ) -> V<String> {
        let v = self.identifier(s, what)?;
        if !seen.insert(v.clone()) {
            return Err(self.err(s.span(), format!("duplicate {what} '{v}'"), fix));
        }
        Ok(v)
    }
}

fn sanitize(s: &str) -> String {
    let out: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .take(64)
        .collect();
    if out.is_empty() {
        "my_name".into()
    } else {
        out
    }
}
