//! Checksums in the files written for reloading: their hex form, the seal of a JSON document, the refusal of a mismatch.
//!
//! A JSON document is sealed by inserting a first member `"crc32c":"<8 hex digits>"`
//! into its object, the CRC-32C of the document's exact text as it was before the
//! insertion; [`open_json`] takes the member out again, recomputes the checksum over the
//! text that remains and refuses a difference. The checksum covers the bytes as written
//! (not a re-serialisation of parsed values), so it does not depend on how floats or
//! maps are formatted, and any edit of the file, whitespace included, is a mismatch.
//!
//! A file written before checksums were recorded has no such member: it is still read,
//! with a warning through the `log` facade ([`warn_no_checksum`]), which the binaries
//! route to their standard error.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::crc32c;

/// The name of the checksum: the member of a sealed JSON document, the safetensors metadata key.
pub const CHECKSUM_KEY: &str = "crc32c";

/// How a mismatch of a whole file names what failed its check.
const WHOLE_FILE: &str = "the file";

/// The text a sealed document starts with, before its checksum's 8 hex digits.
const SEAL_START: &str = "{\"crc32c\":\"";

/// A CRC-32C as the files record it and the errors show it: 8 lowercase hex digits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Crc32c(pub u32);

impl Crc32c {
    /// The checksum of `bytes`.
    pub fn of(bytes: &[u8]) -> Self {
        Crc32c(crc32c(bytes))
    }

    /// Reads the 8 hex digits [`Crc32c`] displays as; `None` for anything else.
    pub fn parse(text: &str) -> Option<Self> {
        if text.len() == 8 && text.bytes().all(|b| b.is_ascii_hexdigit()) {
            u32::from_str_radix(text, 16).ok().map(Crc32c)
        } else {
            None
        }
    }
}

impl fmt::Display for Crc32c {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:08x}", self.0)
    }
}

/// A file, or a part of one, whose contents do not pass their integrity check.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum IntegrityError {
    /// The recorded checksum differs from the one of the contents.
    #[error(
        "{}: {part} does not match its recorded checksum: expected CRC-32C {expected}, found {found} (the file was altered or damaged)",
        path.display()
    )]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// The part checked: "the file", or one of its parts such as "tensor `online`".
        part: String,
        /// The checksum the file records.
        expected: Crc32c,
        /// The checksum of the contents as read.
        found: Crc32c,
    },
    /// The checksum record itself is not in the form this workspace writes.
    #[error("{}: {reason}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong with the record.
        reason: String,
    },
}

impl IntegrityError {
    /// A mismatch of the whole file at `path`.
    pub fn mismatch(path: &Path, expected: Crc32c, found: Crc32c) -> Self {
        IntegrityError::Mismatch {
            path: path.to_owned(),
            part: WHOLE_FILE.into(),
            expected,
            found,
        }
    }
}

/// Checks `bytes` against the checksum `expected` recorded for them; `part` names them in
/// the error ("tensor `online`"), or is empty for the whole file at `path`.
pub fn verify(
    path: &Path,
    part: &str,
    bytes: &[u8],
    expected: Crc32c,
) -> Result<(), IntegrityError> {
    let found = Crc32c::of(bytes);
    if found == expected {
        Ok(())
    } else {
        Err(IntegrityError::Mismatch {
            path: path.to_owned(),
            part: if part.is_empty() { WHOLE_FILE } else { part }.into(),
            expected,
            found,
        })
    }
}

/// Logs (`log::warn!`) that the file at `path` was read without an integrity check, as
/// it records no checksum: one written before checksums were recorded.
pub fn warn_no_checksum(path: &Path) {
    log::warn!(
        "{} carries no checksum (written before checksums were recorded): it is read without an integrity check",
        path.display()
    );
}

/// `json`, the text of a JSON object, with its checksum inserted as the first member.
///
/// # Panics
/// If `json` does not start with `{`: callers seal the objects they serialised.
pub fn seal_json(json: &str) -> String {
    let rest = json
        .strip_prefix('{')
        .expect("seal_json takes the text of a JSON object");
    let separator = if rest.trim_start().starts_with('}') {
        ""
    } else {
        ","
    };
    format!(
        "{SEAL_START}{}\"{separator}{rest}",
        Crc32c::of(json.as_bytes())
    )
}

/// A JSON document read by [`open_json`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OpenedJson {
    /// The document as it was sealed: the file's text without its checksum member.
    pub text: String,
    /// The checksum it was verified against; `None` for a file without one.
    pub checksum: Option<Crc32c>,
}

/// Takes the checksum out of `text`, the contents of the file at `path` written by
/// [`seal_json`], and verifies it.
///
/// A text without a checksum (a file written before they were recorded) is returned as it
/// is, after a [`warn_no_checksum`]; one whose checksum member is anywhere but first, as
/// written, is refused: the file was edited.
pub fn open_json(path: &Path, text: String) -> Result<OpenedJson, IntegrityError> {
    let malformed = |reason: String| IntegrityError::Malformed {
        path: path.to_owned(),
        reason,
    };
    let Some(after) = text.strip_prefix(SEAL_START) else {
        if has_checksum_member(&text) {
            return Err(malformed(format!(
                "its `{CHECKSUM_KEY}` member is not the first one, where it is written: the file was edited"
            )));
        }
        warn_no_checksum(path);
        return Ok(OpenedJson {
            text,
            checksum: None,
        });
    };
    let (digits, rest) = after.split_at_checked(8).unwrap_or((after, ""));
    let (Some(expected), Some(rest)) = (Crc32c::parse(digits), rest.strip_prefix('"')) else {
        return Err(malformed(format!(
            "its `{CHECKSUM_KEY}` is not 8 hex digits in quotes"
        )));
    };
    let rest = rest.strip_prefix(',').unwrap_or(rest);
    let document = format!("{{{rest}");
    verify(path, "", document.as_bytes(), expected)?;
    Ok(OpenedJson {
        text: document,
        checksum: Some(expected),
    })
}

/// Whether `text` is a JSON object with a top-level checksum member.
fn has_checksum_member(text: &str) -> bool {
    #[derive(serde::Deserialize)]
    struct Probe {
        crc32c: Option<serde::de::IgnoredAny>,
    }
    serde_json::from_str::<Probe>(text).is_ok_and(|p| p.crc32c.is_some())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{capture_warnings, warnings_about};

    #[test]
    fn a_checksum_shows_and_parses_as_8_hex_digits() {
        assert_eq!(Crc32c::of(b"123456789").to_string(), "e3069283");
        assert_eq!(Crc32c(0x1a).to_string(), "0000001a");
        assert_eq!(Crc32c::parse("e3069283"), Some(Crc32c(0xE306_9283)));
        for bad in ["e306928", "e30692830", "+3069283", "e306928g", ""] {
            assert_eq!(Crc32c::parse(bad), None, "{bad}");
        }
    }

    #[test]
    fn a_sealed_document_opens_to_the_text_it_was_sealed_from() {
        capture_warnings();
        let path = Path::new("sealed.json");
        for json in [
            "{\n  \"format\": \"x\",\n  \"values\": [0.1, 1e-7]\n}",
            "{\"a\":1}",
            "{}",
            "{ }",
        ] {
            let sealed = seal_json(json);
            assert!(sealed.starts_with("{\"crc32c\":\""), "{sealed}");
            // Still a JSON object, with the checksum as one more member.
            let value: serde_json::Value = serde_json::from_str(&sealed).unwrap();
            assert_eq!(value["crc32c"], Crc32c::of(json.as_bytes()).to_string());
            let opened = open_json(path, sealed).unwrap();
            assert_eq!(opened.text, json);
            assert_eq!(opened.checksum, Some(Crc32c::of(json.as_bytes())));
        }
        assert!(warnings_about(path).is_empty());
    }

    #[test]
    fn an_edited_document_is_refused_with_both_checksums() {
        let path = Path::new("edited.json");
        let json = "{\"epsilon\": 0.5, \"steps\": 10}";
        let sealed = seal_json(json);
        let edited = sealed.replace("0.5", "0.6");
        let err = open_json(path, edited).unwrap_err();
        let expected = Crc32c::of(json.as_bytes());
        let found = Crc32c::of(json.replace("0.5", "0.6").as_bytes());
        assert_eq!(err, IntegrityError::mismatch(path, expected, found));
        let message = err.to_string();
        assert!(
            message.contains("edited.json")
                && message.contains(&expected.to_string())
                && message.contains(&found.to_string()),
            "{message}"
        );

        let digits = sealed.replace(&expected.to_string(), "zzzzzzzz");
        let err = open_json(path, digits).unwrap_err().to_string();
        assert!(err.contains("not 8 hex digits"), "{err}");

        // Moved away from the first place, the checksum is not silently ignored.
        let moved = format!("{{\"epsilon\": 0.5, \"crc32c\": \"{expected}\"}}");
        let err = open_json(path, moved).unwrap_err().to_string();
        assert!(err.contains("not the first one"), "{err}");
    }

    #[test]
    fn a_document_without_a_checksum_opens_with_a_warning_naming_it() {
        capture_warnings();
        let path = Path::new("legacy-document.json");
        let json = "{\"format\": \"old\"}";
        let opened = open_json(path, json.to_string()).unwrap();
        assert_eq!(opened.text, json);
        assert_eq!(opened.checksum, None);
        let warnings = warnings_about(path);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("carries no checksum"), "{warnings:?}");
    }

    #[test]
    fn a_part_that_fails_its_check_is_named() {
        let path = Path::new("model.safetensors");
        let expected = Crc32c::of(b"weights");
        verify(path, "tensor `q.0.weight`", b"weights", expected).unwrap();
        let err = verify(path, "tensor `q.0.weight`", b"weighTs", expected)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("model.safetensors: tensor `q.0.weight` does not match")
                && err.contains(&format!("expected CRC-32C {expected}, found ")),
            "{err}"
        );
    }
}
