//! What reading a sweep needs besides its types ([`super::file`]): the
//! preset pattern, and errors naming the sweep file and the field
//! (`groups[0].members: …`).

use crate::error::SimError;

/// `*` matches any run of characters.
pub(super) fn glob(pattern: &str, name: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == name;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !name.starts_with(first) || name.len() < first.len() + last.len() || !name.ends_with(last) {
        return false;
    }
    let mut rest = &name[first.len()..name.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

/// Errors name the sweep file and the field.
pub(super) struct Ctx<'a> {
    pub(super) source: &'a str,
}

impl Ctx<'_> {
    pub(super) fn err(&self, field: impl Into<String>, problem: impl Into<String>) -> SimError {
        SimError::Config {
            path: self.source.to_owned(),
            field: field.into(),
            problem: problem.into(),
        }
    }
}
