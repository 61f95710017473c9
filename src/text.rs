//! The user's text files (protocols, human specs): read as UTF-8 with an error that says where
//! they stop being text, and messages about them kept readable.

use std::path::Path;

/// A text file's contents, or (what went wrong, the fix when it is not the path): a file that
/// is not UTF-8 is named as such, with the byte where it stops being text.
pub fn read_text(path: &Path) -> Result<String, (String, String)> {
    use std::io::Read;
    // Protocols and specs are a few kB: a cap keeps a wrong path (/dev/zero, a video) from
    // filling memory.
    const LIMIT: u64 = 16 << 20;
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(LIMIT + 1).read_to_end(&mut bytes))
        .map_err(|e| (e.to_string(), String::new()))?;
    if bytes.len() as u64 > LIMIT {
        return Err((
            "it is larger than 16 MiB, which no protocol or spec file is".into(),
            "check the path: it should name a small TOML text file".into(),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(&e.as_bytes()[..at]);
        let line = text.matches('\n').count() + 1;
        (
            format!("it is not UTF-8 text (line {line}, byte {at})"),
            "save the file as UTF-8 (plain text) in your editor".into(),
        )
    })
}

/// Long words in a message (a 100 kB value) are cut, so an error stays readable.
pub fn elide(message: &str) -> String {
    const MAX: usize = 80;
    if message.len() <= 4 * MAX {
        return message.to_string();
    }
    message
        .split(' ')
        .map(|w| {
            let n = w.chars().count();
            if n > MAX {
                let head: String = w.chars().take(MAX / 2).collect();
                format!("{head}...({n} characters)")
            } else {
                w.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}
