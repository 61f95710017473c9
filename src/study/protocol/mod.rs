//! Study protocols: TOML files loaded in two stages, raw serde structs first (`raw`), then a
//! validated [`Study`] (`validate`) in which every name is resolved, every default filled in and
//! every number checked (with `questions` for the forms and `checks` for what both share). This file holds the loading entry
//! points; the types are in `types`.
//!
//! Every error names the file, the line and the fix, because the person reading it is a researcher
//! editing a protocol on study day, not a programmer. The format is documented field by field in
//! `docs/protocols.md`.

pub use crate::text::{elide, read_text};
use std::path::Path;

mod checks;
mod choose;
mod questions;
mod raw;
mod screening;
pub mod types;
mod validate;

use checks::Validator;
use raw::RawProtocol;
pub use types::*;

/// Loads and validates a protocol file.
pub fn load(path: &Path) -> Result<Study, ProtocolError> {
    let text = read_text(path).map_err(|(message, fix)| ProtocolError {
        file: path.to_path_buf(),
        line: None,
        message: format!("cannot read the protocol: {message}"),
        fix: if fix.is_empty() {
            "check the path; shipped protocols are in study_protocols/".into()
        } else {
            fix
        },
    })?;
    parse(&text, path)
}

/// Notes for `check` on spellings that work but are not the documented ones: a question's
/// `kind = ...` (read as `type`, the word docs/protocols.md uses for every form), by line.
pub fn spelling_notes(text: &str) -> Vec<String> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| {
            let l = l.trim_start();
            l.strip_prefix("kind")
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|(i, _)| {
            format!(
                "line {}: `kind` is read as `type`, the word docs/protocols.md uses for every \
                 question (both work)",
                i + 1
            )
        })
        .collect()
}

/// Validates protocol text; `file` is only used in error messages.
pub fn parse(text: &str, file: &Path) -> Result<Study, ProtocolError> {
    let raw: RawProtocol = toml::from_str(text).map_err(|e| toml_error(&e, text, file))?;
    Validator { text, file }.study(raw)
}

/// The sha256 of protocol text, hex, as the manifest records it.
pub fn hash(text: &str) -> String {
    use sha2::{Digest, Sha256};
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// A toml/serde error with the most helpful fix we can name for its kind, and its Rust type
/// names (`i64`, `u64`) said as a person reads them.
fn toml_error(e: &toml::de::Error, text: &str, file: &Path) -> ProtocolError {
    let message = plain_types(e.message().trim());
    let fix = if message.starts_with("missing field") {
        let field = message.split('`').nth(1).unwrap_or("the field");
        missing_fix(field)
    } else if message.starts_with("unknown field") {
        let field = message.split('`').nth(1).unwrap_or("");
        let top_level = message.contains("`study`, `defaults`");
        if top_level && ["name", "title", "seed"].contains(&field) {
            format!("`{field}` belongs in the [study] table: add the line [study] above it")
        } else {
            "remove or rename the field; the message lists the fields this table accepts".into()
        }
    } else if message.starts_with("invalid value") && message.contains("of 0 or more") {
        "write a whole number of 0 or more (seeds and counts cannot be negative), e.g. 7".into()
    } else if message.starts_with("invalid type") || message.starts_with("invalid value") {
        "write the value the message expects: whole numbers without quotes or a decimal point \
         (200), other numbers without quotes (0.05), names in \"quotes\", true or false, lists \
         in [brackets]"
            .into()
    } else if message.starts_with("unknown variant") {
        "use one of the values the message lists".into()
    } else if message.contains("duplicate key") {
        "each key may appear once per table: delete one of them".into()
    } else {
        "check the TOML syntax at this line: key = value, strings in quotes, [table] and \
         [[array]] headers"
            .into()
    };
    let line = e.span().map(|s| line_of(text, s.start));
    if message.contains("duplicate key")
        && let Some(err) = single_bracket_header(text, line, file)
    {
        return err;
    }
    ProtocolError {
        file: file.to_path_buf(),
        line,
        message: elide(&message),
        fix,
    }
}

/// serde's type names as a protocol's reader knows them.
fn plain_types(message: &str) -> String {
    let mut m = message.to_string();
    for (rust, plain) in [
        ("expected u64", "expected a whole number of 0 or more"),
        ("expected u32", "expected a whole number of 0 or more"),
        ("expected usize", "expected a whole number of 0 or more"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected a boolean", "expected true or false"),
        ("floating point `", "decimal number `"),
        // toml reads a number too large for 64 bits as a 128-bit one before refusing it.
        ("` as i128", "` (too large)"),
    ] {
        m = m.replace(rust, plain);
    }
    m
}

/// What to add for a missing field: a table gets its header and fields, a key its line.
fn missing_fix(field: &str) -> String {
    match field {
        "study" => "add a [study] table at the top, with its fields: name = \"my_study\", \
                    title = \"...\" and seed = 1 (docs/protocols.md, \"[study]\")"
            .into(),
        "conditions" => "add at least one [[conditions]] table with its [[conditions.blocks]] \
                         (docs/protocols.md, \"[[conditions]]\")"
            .into(),
        "blocks" => "add at least one [[conditions.blocks]] table under this condition \
                     (docs/protocols.md, \"[[conditions.blocks]]\")"
            .into(),
        "questions" => "add at least one [[screening.questions]] table (id, type, text and a \
                        correct answer) under [screening] (docs/protocols.md, \"[screening]\")"
            .into(),
        _ => format!(
            "add `{field} = ...` to the table at this line (docs/protocols.md lists every field)"
        ),
    }
}

/// A "duplicate key" at a table header, because one entry of a list of tables (`[[name]]`) was
/// written `[name]`: toml blames the next `[[name]]`; the line to fix is the `[name]` one.
fn single_bracket_header(text: &str, line: Option<usize>, file: &Path) -> Option<ProtocolError> {
    let blamed = text.lines().nth(line? - 1)?.trim();
    let name = blamed
        .strip_prefix("[[")
        .and_then(|r| r.strip_suffix("]]"))
        .or_else(|| blamed.strip_prefix('[').and_then(|r| r.strip_suffix(']')))?
        .trim();
    let (at, _) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.trim() == format!("[{name}]"))?;
    Some(ProtocolError {
        file: file.to_path_buf(),
        line: Some(at + 1),
        message: format!(
            "[{name}] is written as a single table, but [[{name}]] elsewhere makes {name} a list \
             of tables"
        ),
        fix: format!("write [[{name}]] (double brackets) here, as for every entry of the list"),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_kind_line_gets_a_note_and_a_type_line_none() {
        let text = "[[demographics.fields]]\nid = \"age\"\nkind = \"number\"\n\
                    [[surveys.items]]\ntype = \"likert\"\n  kind=\"text\"\nkindness = 1\n";
        let notes = super::spelling_notes(text);
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(notes[0].starts_with("line 3:"), "{notes:?}");
        assert!(notes[1].starts_with("line 6:"), "{notes:?}");
    }
}
