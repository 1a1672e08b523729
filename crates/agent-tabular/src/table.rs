//! The Q-table: one row of action values per state, saved as JSON with its shape and env.
//!
//! The file is sealed with [`rl_io::seal_json`]: its first member `crc32c` is the
//! CRC-32C of the rest of its text, so that an altered or damaged table is refused with
//! both checksums; a table written before checksums were recorded loads with a warning
//! through the `log` facade. Every entry is finite, as Q-learning from zeros with finite
//! rewards and value iteration keep them, and JSON can hold no other: saving a NaN or
//! infinite entry is refused, and so is loading one. Nothing is allocated from the
//! counts the file declares: they are compared with the caller's, and the values are
//! the arrays parsed from the file.

use std::path::Path;

use ndarray::Array2;
use serde::{Deserialize, Serialize};

use crate::{Error, Result};

/// Action values `Q[state, action]` for a discrete environment.
#[derive(Debug, Clone, PartialEq)]
pub struct QTable {
    values: Array2<f64>,
    env_id: String,
}

/// The JSON layout of a saved table.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Saved {
    format: String,
    env: String,
    num_states: usize,
    num_actions: usize,
    values: Vec<Vec<f64>>,
}

const FORMAT: &str = "q-table/v1";

impl QTable {
    /// A table of zeros, as the study starts from, for the env named `env_id`.
    pub fn zeros(num_states: usize, num_actions: usize, env_id: impl Into<String>) -> Self {
        QTable {
            values: Array2::zeros((num_states, num_actions)),
            env_id: env_id.into(),
        }
    }

    /// A table from given values.
    pub fn from_values(values: Array2<f64>, env_id: impl Into<String>) -> Self {
        QTable {
            values,
            env_id: env_id.into(),
        }
    }

    /// Number of states (rows).
    pub fn num_states(&self) -> usize {
        self.values.nrows()
    }
    /// Number of actions (columns).
    pub fn num_actions(&self) -> usize {
        self.values.ncols()
    }
    /// The environment this table belongs to.
    pub fn env_id(&self) -> &str {
        &self.env_id
    }
    /// All values.
    pub fn values(&self) -> &Array2<f64> {
        &self.values
    }
    /// All values, mutably.
    pub fn values_mut(&mut self) -> &mut Array2<f64> {
        &mut self.values
    }
    /// The action values of one state.
    pub fn row(&self, state: usize) -> &[f64] {
        let n = self.num_actions();
        &self.as_slice()[state * n..(state + 1) * n]
    }

    /// The values in row-major order.
    pub(crate) fn as_slice(&self) -> &[f64] {
        self.values
            .as_slice()
            .expect("the table is always stored in standard layout")
    }
    pub(crate) fn as_slice_mut(&mut self) -> &mut [f64] {
        self.values
            .as_slice_mut()
            .expect("the table is always stored in standard layout")
    }

    /// The greedy action of `state`; ties go to the lowest index, as `numpy.argmax`.
    pub fn greedy_action(&self, state: usize) -> usize {
        argmax(self.row(state))
    }

    /// The largest action value of `state`.
    pub fn max_value(&self, state: usize) -> f64 {
        max_of(self.row(state))
    }

    /// Writes the table as sealed JSON, atomically (a temporary file synced and renamed
    /// into place); refused if an entry is NaN or infinite, which JSON cannot hold.
    pub fn save(&self, path: &Path) -> Result<()> {
        if let Some(entry) = self.first_non_finite() {
            return Err(Error::NonFinite {
                path: path.to_owned(),
                entry,
            });
        }
        let saved = Saved {
            format: FORMAT.into(),
            env: self.env_id.clone(),
            num_states: self.num_states(),
            num_actions: self.num_actions(),
            values: self.values.rows().into_iter().map(|r| r.to_vec()).collect(),
        };
        let text = serde_json::to_string(&saved).expect("a table always serialises");
        Ok(rl_io::write_atomic(
            path,
            rl_io::seal_json(&text).as_bytes(),
        )?)
    }

    /// The first entry that is NaN or infinite, as `Q[state, action] = value`.
    fn first_non_finite(&self) -> Option<String> {
        let n = self.num_actions();
        let index = self.as_slice().iter().position(|v| !v.is_finite())?;
        Some(format!(
            "Q[{}, {}] = {}",
            index / n,
            index % n,
            self.as_slice()[index]
        ))
    }

    /// Reads a table saved by [`QTable::save`] and checks it fits: it must belong to
    /// `env_id` and have `num_states` x `num_actions` values.
    pub fn load(path: &Path, env_id: &str, num_states: usize, num_actions: usize) -> Result<Self> {
        let refuse = |reason: String| Error::Load {
            path: path.to_owned(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            action: "reading",
            path: path.to_owned(),
            source,
        })?;
        let text = rl_io::open_json(path, text)?.text;
        let saved: Saved =
            serde_json::from_str(&text).map_err(|e| refuse(format!("not a Q-table file: {e}")))?;
        if saved.format != FORMAT {
            return Err(refuse(format!(
                "format is {:?}, expected {FORMAT:?}",
                saved.format
            )));
        }
        if saved.env != env_id {
            return Err(refuse(format!(
                "it belongs to {:?}, not {env_id:?}",
                saved.env
            )));
        }
        if (saved.num_states, saved.num_actions) != (num_states, num_actions) {
            return Err(refuse(format!(
                "its shape is {} states x {} actions, expected {num_states} x {num_actions}",
                saved.num_states, saved.num_actions
            )));
        }
        if saved.values.len() != num_states || saved.values.iter().any(|r| r.len() != num_actions) {
            return Err(refuse(format!(
                "the values do not form {num_states} rows of {num_actions}"
            )));
        }
        let flat: Vec<f64> = saved.values.into_iter().flatten().collect();
        let values = Array2::from_shape_vec((num_states, num_actions), flat)
            .expect("the shape was checked above");
        let table = QTable {
            values,
            env_id: saved.env,
        };
        match table.first_non_finite() {
            Some(entry) => Err(Error::NonFinite {
                path: path.to_owned(),
                entry,
            }),
            None => Ok(table),
        }
    }
}

/// The largest value (the table holds no NaN: every entry is a finite update).
#[inline]
pub(crate) fn max_of(values: &[f64]) -> f64 {
    let mut best = values[0];
    for &v in &values[1..] {
        if v > best {
            best = v;
        }
    }
    best
}

/// Index of the first largest value.
#[inline]
pub(crate) fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate().skip(1) {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// The greedy action of one row and its value: [`argmax`] and [`max_of`] at once,
/// with the same comparisons in the same order, so the same results bit for bit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Greedy {
    /// The largest value, `max_of(row)`.
    pub(crate) value: f64,
    /// The index of its first occurrence, `argmax(row)`.
    pub(crate) action: u32,
}

impl Greedy {
    /// The greedy action and value of `row`, without branches on the values.
    #[inline]
    pub(crate) fn of(row: &[f64]) -> Greedy {
        let mut value = row[0];
        let mut action = 0;
        for (i, &v) in row.iter().enumerate().skip(1) {
            let better = v > value;
            action = std::hint::select_unpredictable(better, i, action);
            value = std::hint::select_unpredictable(better, v, value);
        }
        Greedy {
            value,
            action: action as u32,
        }
    }
}

impl Greedy {
    /// Whether `self`, `Greedy::of` a row, is still `Greedy::of` it once the
    /// entry `action` is set to `new`, without a scan: when the greedy entry
    /// does not decrease, or another one stays below the greatest value.
    ///
    /// `Greedy::of` a row whose first entry is a number is its greatest number
    /// and the first index holding it: NaNs are passed over. So if the greedy
    /// entry grows it stays the greatest and the first (the ones before it were
    /// smaller); if another entry stays below the greatest, the greatest and its
    /// first index do not change. Every other case (a new greatest value, a tie,
    /// a decrease of the greatest, a NaN) is left to a scan.
    #[inline]
    pub(crate) fn keeps(&mut self, action: usize, new: f64) -> bool {
        if action == self.action as usize {
            if new >= self.value {
                self.value = new;
                return true;
            }
            false
        } else {
            new < self.value
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[0.0, 1.0, 1.0]), 1);
        assert_eq!(argmax(&[0.0, 0.0]), 0);
        assert_eq!(argmax(&[-3.0, -2.0, -5.0]), 1);
    }

    /// `Greedy::of` is `argmax` and `max_of` bit for bit on every row of six
    /// values drawn from ties, both zeros and NaN.
    #[test]
    fn greedy_of_a_row_is_argmax_and_max_of() {
        let values = [-1.0, -0.0, 0.0, 2.5, f64::NAN];
        for code in 0..values.len().pow(6) {
            let row: Vec<f64> = (0..6)
                .map(|i| values[code / values.len().pow(i) % values.len()])
                .collect();
            let g = Greedy::of(&row);
            assert_eq!(g.action as usize, argmax(&row), "{row:?}");
            assert_eq!(g.value.to_bits(), max_of(&row).to_bits(), "{row:?}");
        }
    }

    /// Where `keeps` says the greedy entry of a row survives an update, it is
    /// `Greedy::of` the updated row bit for bit: every row of five values drawn
    /// from ties, both zeros and NaN, every entry, every new value.
    #[test]
    fn a_kept_greedy_entry_is_that_of_the_updated_row() {
        let values = [-1.0, -0.0, 0.0, 2.5, f64::NAN];
        let (mut kept, mut scanned) = (0, 0);
        for code in 0..values.len().pow(5) {
            let row: Vec<f64> = (0..5)
                .map(|i| values[code / values.len().pow(i) % values.len()])
                .collect();
            for action in 0..row.len() {
                for &new in &values {
                    let mut g = Greedy::of(&row);
                    let mut updated = row.clone();
                    updated[action] = new;
                    if g.keeps(action, new) {
                        let want = Greedy::of(&updated);
                        assert_eq!(g.action, want.action, "{row:?} [{action}] = {new}");
                        assert_eq!(
                            g.value.to_bits(),
                            want.value.to_bits(),
                            "{row:?} [{action}] = {new}"
                        );
                        kept += 1;
                    } else {
                        scanned += 1;
                    }
                }
            }
        }
        assert!(
            kept > 10_000 && scanned > 10_000,
            "{kept} kept, {scanned} scanned"
        );
    }

    use rl_io::testing::{capture_warnings, warnings_about};

    fn temp_path(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("agent-tabular-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("q.json")
    }

    #[test]
    fn save_and_load_round_trip() {
        let mut t = QTable::zeros(3, 2, "Toy");
        t.values_mut()[[1, 1]] = -2.5;
        t.values_mut()[[2, 0]] = 0.125;
        let path = temp_path("round");
        t.save(&path).unwrap();
        let back = QTable::load(&path, "Toy", 3, 2).unwrap();
        assert_eq!(back, t);
    }

    #[test]
    fn load_refuses_a_wrong_shape_or_env_or_garbage() {
        let path = temp_path("refuse");
        QTable::zeros(3, 2, "Toy").save(&path).unwrap();
        let err = QTable::load(&path, "Toy", 500, 6).unwrap_err().to_string();
        assert!(
            err.contains("its shape is 3 states x 2 actions, expected 500 x 6"),
            "{err}"
        );
        let err = QTable::load(&path, "Taxi-v3", 3, 2)
            .unwrap_err()
            .to_string();
        assert!(err.contains("belongs to \"Toy\""), "{err}");
        std::fs::write(&path, "{\"format\": \"q-table/v1\", \"env\"").unwrap();
        let err = QTable::load(&path, "Toy", 3, 2).unwrap_err().to_string();
        assert!(err.contains("not a Q-table file"), "{err}");
        std::fs::write(
            &path,
            r#"{"format":"q-table/v1","env":"Toy","num_states":2,"num_actions":2,"values":[[0,0],[0]]}"#,
        )
        .unwrap();
        let err = QTable::load(&path, "Toy", 2, 2).unwrap_err().to_string();
        assert!(err.contains("do not form 2 rows of 2"), "{err}");
    }

    fn toy_table() -> QTable {
        let mut t = QTable::zeros(3, 2, "Toy");
        t.values_mut()[[1, 1]] = -2.5;
        t.values_mut()[[2, 0]] = 0.125;
        t
    }

    #[test]
    fn an_altered_or_damaged_table_is_refused_with_the_file_and_both_checksums() {
        let path = temp_path("altered");
        toy_table().save(&path).unwrap();
        let sealed = std::fs::read_to_string(&path).unwrap();
        let opened = rl_io::open_json(&path, sealed.clone()).unwrap();
        let expected = opened.checksum.unwrap();
        assert_eq!(expected, rl_io::Crc32c::of(opened.text.as_bytes()));

        // A value overwritten with NaN (not even JSON), another with a flipped bit.
        let nan = sealed.replacen("-2.5", "NaN", 1);
        let mut flipped = sealed.clone().into_bytes();
        let at = sealed.find("0.125").unwrap() + 2;
        flipped[at] ^= 0x01;
        let flipped = String::from_utf8(flipped).unwrap();
        for damaged in [nan, flipped] {
            assert_ne!(damaged, sealed);
            std::fs::write(&path, &damaged).unwrap();
            let found = rl_io::Crc32c::of(
                format!("{{{}", &damaged["{\"crc32c\":\"12345678\",".len()..]).as_bytes(),
            );
            let err = QTable::load(&path, "Toy", 3, 2).unwrap_err();
            assert!(
                matches!(&err, Error::Integrity(rl_io::IntegrityError::Mismatch { expected: e, found: f, .. })
                    if (*e, *f) == (expected, found)),
                "{err}"
            );
            let message = err.to_string();
            assert!(
                message.contains("q.json")
                    && message.contains(&format!("expected CRC-32C {expected}, found {found}")),
                "{message}"
            );
        }
    }

    #[test]
    fn a_table_written_before_checksums_loads_with_a_warning_naming_it() {
        capture_warnings();
        let path = temp_path("legacy");
        let t = toy_table();
        t.save(&path).unwrap();
        let sealed = std::fs::read_to_string(&path).unwrap();
        assert!(warnings_about(&path).is_empty());
        let unsealed = rl_io::open_json(&path, sealed).unwrap().text;
        assert!(!unsealed.contains("crc32c"));
        std::fs::write(&path, unsealed).unwrap();
        assert_eq!(QTable::load(&path, "Toy", 3, 2).unwrap(), t);
        let warnings = warnings_about(&path);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("carries no checksum"), "{warnings:?}");
    }

    #[test]
    fn a_non_finite_entry_is_neither_saved_nor_loaded() {
        let path = temp_path("non-finite");
        let mut t = toy_table();
        t.values_mut()[[2, 1]] = f64::NEG_INFINITY;
        let err = t.save(&path).unwrap_err().to_string();
        assert!(
            err.ends_with("q.json: Q[2, 1] = -inf is not finite, but Q-values are finite numbers"),
            "{err}"
        );
        // JSON holds no infinity: a number too large for an f64 is refused, checksum or not.
        let text = r#"{"format":"q-table/v1","env":"Toy","num_states":1,"num_actions":2,"values":[[0,1e999]]}"#;
        std::fs::write(&path, rl_io::seal_json(text)).unwrap();
        assert!(QTable::load(&path, "Toy", 1, 2).is_err());
    }
}
