//! TEMPORARY experiment knobs for issue 24 measurements (INFSIM_EXP=flag,flag,key=value).
use std::sync::OnceLock;

pub fn get() -> &'static str {
    static S: OnceLock<String> = OnceLock::new();
    S.get_or_init(|| std::env::var("INFSIM_EXP").unwrap_or_default())
}

pub fn has(flag: &str) -> bool {
    get().split(',').any(|f| f == flag)
}

pub fn val(key: &str) -> Option<&'static str> {
    get()
        .split(',')
        .find_map(|f| f.strip_prefix(key).and_then(|r| r.strip_prefix('=')))
}
