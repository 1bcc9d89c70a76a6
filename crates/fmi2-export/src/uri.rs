//! The `fmuResourceLocation` argument of `fmi2Instantiate` (FMI 2.0 §2.1.5,
//! checklist section D): a `file` URI in any of the forms importers send.

use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::PathBuf;

/// Why a resource location could not be turned into a directory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum UriError {
    /// A scheme other than `file` (e.g. `http://`).
    NotFile(String),
    /// `file://host/...` with a host other than `localhost`.
    RemoteHost(String),
    /// A `%` not followed by two hex digits.
    BadEscape(String),
    /// A relative reference.
    Relative(String),
}

impl std::fmt::Display for UriError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UriError::NotFile(s) => write!(f, "'{s}' is not a file URI"),
            UriError::RemoteHost(s) => write!(f, "'{s}' names a remote host"),
            UriError::BadEscape(s) => write!(f, "'{s}' has an invalid percent-escape"),
            UriError::Relative(s) => write!(f, "'{s}' is not an absolute location"),
        }
    }
}

impl std::error::Error for UriError {}

fn percent_decode(s: &str, whole: &str) -> Result<Vec<u8>, UriError> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok());
            match hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                Some(b) => out.push(b),
                None => return Err(UriError::BadEscape(whole.to_owned())),
            }
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Ok(out)
}

/// The directory a resource location names. Accepts `file:///p`, `file:/p`,
/// `file://localhost/p` (scheme case-insensitive, trailing `/` optional,
/// percent-encoding decoded) and, leniently, a plain absolute path.
pub fn resource_directory(location: &str) -> Result<PathBuf, UriError> {
    let path_part = if let Some(colon) = location.find(':') {
        let (scheme, rest) = location.split_at(colon);
        let rest = &rest[1..];
        if !scheme.eq_ignore_ascii_case("file") {
            return Err(UriError::NotFile(location.to_owned()));
        }
        if let Some(authority_and_path) = rest.strip_prefix("//") {
            let slash = authority_and_path
                .find('/')
                .unwrap_or(authority_and_path.len());
            let (host, path) = authority_and_path.split_at(slash);
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(UriError::RemoteHost(location.to_owned()));
            }
            path
        } else {
            rest
        }
    } else {
        location
    };
    if !path_part.starts_with('/') {
        return Err(UriError::Relative(location.to_owned()));
    }
    let bytes = percent_decode(path_part, location)?;
    Ok(PathBuf::from(OsString::from_vec(bytes)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_file_form_gives_the_same_directory() {
        for s in [
            "file:///tmp/fmu/resources",
            "file:///tmp/fmu/resources/",
            "file:/tmp/fmu/resources",
            "file://localhost/tmp/fmu/resources",
            "FILE:///tmp/fmu/resources",
            "file:///tmp/%66mu/resources",
            "/tmp/fmu/resources",
        ] {
            let p = resource_directory(s).expect(s);
            assert_eq!(
                p.components().collect::<Vec<_>>(),
                PathBuf::from("/tmp/fmu/resources")
                    .components()
                    .collect::<Vec<_>>(),
                "{s}"
            );
        }
    }

    #[test]
    fn percent_escapes_are_decoded() {
        assert_eq!(
            resource_directory("file:///a%20b/c%25d/e%2Bf/g%40h/%7Bguid%7D").ok(),
            Some(PathBuf::from("/a b/c%d/e+f/g@h/{guid}"))
        );
        assert_eq!(
            resource_directory("file:///caf%C3%A9").ok(),
            Some(PathBuf::from("/café"))
        );
    }

    #[test]
    fn other_forms_are_refused_with_a_reason() {
        assert!(matches!(
            resource_directory("http://example.com/r"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            resource_directory("file://server/share"),
            Err(UriError::RemoteHost(_))
        ));
        assert!(matches!(
            resource_directory("file:///bad%2"),
            Err(UriError::BadEscape(_))
        ));
        assert!(matches!(
            resource_directory("file:///bad%zz"),
            Err(UriError::BadEscape(_))
        ));
        assert!(matches!(
            resource_directory("relative/dir"),
            Err(UriError::Relative(_))
        ));
        assert!(matches!(resource_directory(""), Err(UriError::Relative(_))));
    }
}
