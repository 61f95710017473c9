//! Helpers shared by the replay tests: where the golden logs are, copying a session into a temp
//! dir, and editing one CSV cell.

#![allow(dead_code)]

use std::fs;
use std::path::{Path, PathBuf};

/// tests/golden/: one folder per golden log, each with `protocol.toml` and `session/`.
pub fn golden_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// The golden logs' names, sorted.
pub fn golden_names() -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(golden_root())
        .expect("tests/golden exists")
        .flatten()
        .filter(|e| e.path().join("protocol.toml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

pub fn golden_session(name: &str) -> PathBuf {
    golden_root().join(name).join("session")
}

pub fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap();
    for e in fs::read_dir(from).unwrap().flatten() {
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            fs::copy(e.path(), target).unwrap();
        }
    }
}

/// A copy of golden log `name` in a fresh temp dir; the session folder is `.1`.
pub fn golden_copy(name: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("session");
    copy_dir(&golden_session(name), &dir);
    (tmp, dir)
}

/// Reads a CSV file as its header and string rows.
pub fn read_table(path: &Path) -> (csv::StringRecord, Vec<csv::StringRecord>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().clone();
    let rows = r.records().map(|x| x.unwrap()).collect();
    (header, rows)
}

/// Rewrites cell (`row`, `column`) of a CSV file (row 0 = the first data row) with `f(old)`;
/// returns the old and new text.
pub fn edit_cell(
    path: &Path,
    row: usize,
    column: &str,
    f: impl FnOnce(&str) -> String,
) -> (String, String) {
    let (header, mut rows) = read_table(path);
    let col = header
        .iter()
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("{} has no column {column}", path.display()));
    let old = rows[row][col].to_string();
    let new = f(&old);
    assert_ne!(old, new, "the edit must change the cell");
    let mut cells: Vec<String> = rows[row].iter().map(str::to_string).collect();
    cells[col] = new.clone();
    rows[row] = csv::StringRecord::from(cells);
    let mut w = csv::Writer::from_path(path).unwrap();
    w.write_record(&header).unwrap();
    for r in &rows {
        w.write_record(r).unwrap();
    }
    w.flush().unwrap();
    (old, new)
}

/// The value of `column` in data row `row` of a CSV file.
pub fn cell(path: &Path, row: usize, column: &str) -> String {
    let (header, rows) = read_table(path);
    let col = header.iter().position(|h| h == column).unwrap();
    rows[row][col].to_string()
}
