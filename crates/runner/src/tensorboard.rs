//! TensorBoard event files of scalar metrics, so a run's curves open in TensorBoard as the
//! study's did.
//!
//! No crate on the registry writes them without a Protocol Buffers compiler at build time,
//! so this writes the few messages it needs by hand. The format (TensorFlow's
//! `core/util/event.proto`, `summary.proto` and the TFRecord framing of
//! `core/lib/io/record_writer.cc`): each record is its length as a little-endian u64, the
//! masked CRC-32C of those 8 bytes, the serialized `Event`, and the masked CRC-32C of it.
//! The first event carries `file_version = "brain.Event:2"`; each scalar is an `Event` with
//! `wall_time` (field 1, double), `step` (field 2, int64) and `summary` (field 5), whose
//! `value` (field 1) holds `tag` (field 1, string) and `simple_value` (field 2, float).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result};
use rl_io::AtomicFile;

/// TFRecord's masked CRC: rotated right by 15 bits plus a constant.
fn masked_crc(bytes: &[u8]) -> u32 {
    rl_io::crc32c(bytes)
        .rotate_right(15)
        .wrapping_add(0xa282_ead8)
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// Field key: number and wire type (0 varint, 1 fixed64, 2 length-delimited, 5 fixed32).
fn key(out: &mut Vec<u8>, field: u64, wire: u64) {
    varint(out, (field << 3) | wire);
}

fn bytes_field(out: &mut Vec<u8>, field: u64, bytes: &[u8]) {
    key(out, field, 2);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

fn event(wall_time: f64, step: u64, body: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut out = Vec::with_capacity(64);
    key(&mut out, 1, 1);
    out.extend_from_slice(&wall_time.to_le_bytes());
    key(&mut out, 2, 0);
    varint(&mut out, step);
    body(&mut out);
    out
}

fn scalar_event(wall_time: f64, step: u64, tag: &str, value: f32) -> Vec<u8> {
    event(wall_time, step, |out| {
        let mut v = Vec::with_capacity(tag.len() + 8);
        bytes_field(&mut v, 1, tag.as_bytes());
        key(&mut v, 2, 5);
        v.extend_from_slice(&value.to_le_bytes());
        let mut summary = Vec::with_capacity(v.len() + 2);
        bytes_field(&mut summary, 1, &v);
        bytes_field(out, 5, &summary);
    })
}

/// Writes one event file into a log folder; the file appears under its final name on
/// [`EventWriter::finish`].
#[derive(Debug)]
pub struct EventWriter {
    path: PathBuf,
    name: String,
    out: AtomicFile,
}

impl EventWriter {
    /// Starts `events.out.tfevents.<unix time>.<name>` in `dir` (created if needed).
    pub fn create(dir: &Path, name: &str) -> Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let now = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default();
        let path = dir.join(format!("events.out.tfevents.{}.{name}", now.as_secs()));
        // A hidden temporary name: TensorBoard reads every file named `*tfevents*`.
        let tmp = dir.join(format!(".events.{name}.tmp"));
        let mut writer = EventWriter {
            out: AtomicFile::create_via(&path, &tmp)?,
            path,
            name: name.to_string(),
        };
        let first = event(now.as_secs_f64(), 0, |out| {
            bytes_field(out, 3, b"brain.Event:2");
        });
        writer.record(&first)?;
        Ok(writer)
    }

    fn record(&mut self, data: &[u8]) -> Result<()> {
        let len = (data.len() as u64).to_le_bytes();
        let framed = [
            &len[..],
            &masked_crc(&len).to_le_bytes(),
            data,
            &masked_crc(data).to_le_bytes(),
        ];
        for part in framed {
            self.out
                .write_all(part)
                .with_context(|| format!("writing {}", self.path.display()))?;
        }
        Ok(())
    }

    /// Adds the value of `tag` at `step`.
    pub fn scalar(&mut self, tag: &str, step: u64, value: f64) -> Result<()> {
        let wall = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .unwrap_or_default()
            .as_secs_f64();
        self.record(&scalar_event(wall, step, tag, value as f32))
    }

    /// Syncs the file and moves it into place, then removes the folder's older event files
    /// of the same name: a run written again into its folder (a resumed run that had
    /// already written its records before it was interrupted) leaves one file, not two
    /// that TensorBoard would show as one doubled curve.
    pub fn finish(self) -> Result<PathBuf> {
        self.out.commit()?;
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let entries =
            std::fs::read_dir(dir).with_context(|| format!("listing {}", dir.display()))?;
        for entry in entries {
            let entry = entry.with_context(|| format!("listing {}", dir.display()))?;
            let file = entry.file_name().to_string_lossy().into_owned();
            // `events.out.tfevents.<seconds>.<name>`, as `create` names them.
            let stale = file
                .strip_prefix("events.out.tfevents.")
                .and_then(|rest| rest.split_once('.'))
                .is_some_and(|(secs, name)| {
                    name == self.name && secs.bytes().all(|b| b.is_ascii_digit())
                })
                && entry.path() != self.path;
            if stale {
                std::fs::remove_file(entry.path())
                    .with_context(|| format!("removing {}", entry.path().display()))?;
            }
        }
        Ok(self.path)
    }
}

/// Reads back the `(tag, step, value)` scalars of an event file written by [`EventWriter`],
/// checking every record's checksums.
pub fn read_scalars(path: &Path) -> Result<Vec<(String, u64, f32)>> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let mut scalars = Vec::new();
    let mut at = 0;
    let corrupt = |what: &str| anyhow::anyhow!("{}: {what}", path.display());
    while at < bytes.len() {
        let header = bytes
            .get(at..at + 12)
            .ok_or_else(|| corrupt("truncated record header"))?;
        let len = u64::from_le_bytes(header[..8].try_into().expect("8 bytes")) as usize;
        if masked_crc(&header[..8]).to_le_bytes() != header[8..12] {
            return Err(corrupt("bad length checksum"));
        }
        let data = bytes
            .get(at + 12..at + 12 + len)
            .ok_or_else(|| corrupt("truncated record"))?;
        let crc = bytes
            .get(at + 12 + len..at + 16 + len)
            .ok_or_else(|| corrupt("truncated record checksum"))?;
        if masked_crc(data).to_le_bytes() != crc {
            return Err(corrupt("bad data checksum"));
        }
        if let Some(scalar) = parse_scalar(data) {
            scalars.push(scalar);
        }
        at += 16 + len;
    }
    Ok(scalars)
}

/// The fields of a message: (field number, wire type, payload).
fn fields(mut data: &[u8]) -> Option<Vec<(u64, u64, &[u8])>> {
    fn read_varint(data: &mut &[u8]) -> Option<u64> {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let (&b, rest) = data.split_first()?;
            *data = rest;
            v |= u64::from(b & 0x7f) << shift;
            if b & 0x80 == 0 {
                return Some(v);
            }
        }
        None
    }
    let mut out = Vec::new();
    while !data.is_empty() {
        let k = read_varint(&mut data)?;
        let (field, wire) = (k >> 3, k & 7);
        let len = match wire {
            0 => {
                let before = data;
                read_varint(&mut data)?;
                out.push((field, wire, &before[..before.len() - data.len()]));
                continue;
            }
            1 => 8,
            5 => 4,
            2 => read_varint(&mut data)? as usize,
            _ => return None,
        };
        let (payload, rest) = (data.get(..len)?, data.get(len..)?);
        out.push((field, wire, payload));
        data = rest;
    }
    Some(out)
}

fn parse_scalar(event: &[u8]) -> Option<(String, u64, f32)> {
    let top = fields(event)?;
    let step = top.iter().find(|f| f.0 == 2).map_or(0, |f| {
        f.2.iter()
            .rev()
            .fold(0u64, |v, &b| (v << 7) | u64::from(b & 0x7f))
    });
    let summary = top.iter().find(|f| f.0 == 5)?.2;
    let value = fields(summary)?.into_iter().find(|f| f.0 == 1)?.2;
    let value = fields(value)?;
    let tag = std::str::from_utf8(value.iter().find(|f| f.0 == 1)?.2).ok()?;
    let v = value.iter().find(|f| f.0 == 2 && f.1 == 5)?.2;
    Some((
        tag.to_string(),
        step,
        f32::from_le_bytes(v.try_into().ok()?),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scalars_read_back_and_corruption_is_detected() {
        let dir = std::env::temp_dir().join(format!("tb-test-{}", std::process::id()));
        let mut w = EventWriter::create(&dir, "toy").unwrap();
        w.scalar("a/return", 3, 1.5).unwrap();
        w.scalar("a/return", 300, -2.25).unwrap();
        w.scalar("b", 1 << 40, 7.0).unwrap();
        let path = w.finish().unwrap();
        assert!(
            path.file_name()
                .unwrap()
                .to_string_lossy()
                .contains("tfevents")
        );
        let scalars = read_scalars(&path).unwrap();
        assert_eq!(
            scalars,
            vec![
                ("a/return".to_string(), 3, 1.5),
                ("a/return".to_string(), 300, -2.25),
                ("b".to_string(), 1 << 40, 7.0)
            ]
        );
        let mut bytes = std::fs::read(&path).unwrap();
        let last = bytes.len() - 6;
        bytes[last] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        let err = read_scalars(&path).unwrap_err().to_string();
        assert!(err.contains("checksum"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writing_a_log_again_leaves_one_event_file_of_that_name() {
        let dir = std::env::temp_dir().join(format!("tb-again-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // An event file of an earlier write, and one of another log that must stay.
        std::fs::write(dir.join("events.out.tfevents.1.toy"), b"").unwrap();
        std::fs::write(dir.join("events.out.tfevents.1.other"), b"").unwrap();
        std::fs::write(dir.join("events.out.tfevents.1.x.toy"), b"").unwrap();
        let mut w = EventWriter::create(&dir, "toy").unwrap();
        w.scalar("a", 1, 2.0).unwrap();
        let path = w.finish().unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let kept = path.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(
            names,
            vec![
                "events.out.tfevents.1.other".to_string(),
                "events.out.tfevents.1.x.toy".to_string(),
                kept
            ]
        );
        assert_eq!(read_scalars(&path).unwrap().len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
