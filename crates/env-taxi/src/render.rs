//! The ANSI text render, character for character as Gymnasium's `render_mode="ansi"`.

use crate::map::{ACTION_NAMES, IN_TAXI, LOCS, MAP, NUM_ACTIONS};
use crate::{Error, Result};

/// Terminal colour numbers of Gymnasium's `utils.colorize` (foreground; +10 highlights).
const YELLOW: u8 = 33;
const GREEN: u8 = 32;
const BLUE: u8 = 34;
const MAGENTA: u8 = 35;
/// Added to a colour number to colour the background instead.
const HIGHLIGHT: u8 = 10;

/// Wrap `text` in an SGR colour escape: `ESC[<n>[;1]m text ESC[0m`.
fn colorize(text: &str, color: u8, bold: bool, highlight: bool) -> String {
    let num = if highlight { color + HIGHLIGHT } else { color };
    let bold = if bold { ";1" } else { "" };
    format!("\x1b[{num}{bold}m{text}\x1b[0m")
}

/// The text Gymnasium's ANSI render returns for `state`, with the line
/// below the map naming `last_action` (`"  (North)"`), or empty when there
/// was none yet, as right after `reset`.
///
/// The taxi's square is highlighted yellow while the passenger waits and
/// green (a space drawn as `_`) with the passenger aboard; the waiting
/// passenger's pad letter is bold blue and the destination's magenta. Each
/// colouring wraps what is already there, so where they meet the escapes nest
/// exactly as in Gymnasium.
pub fn render_ansi(state: usize, last_action: Option<usize>) -> Result<String> {
    let (row, col, pass_loc, dest) = crate::decode(state)?;
    if let Some(action) = last_action.filter(|&a| a >= NUM_ACTIONS) {
        return Err(Error::InvalidAction { action });
    }
    let mut cells: Vec<Vec<String>> = MAP
        .iter()
        .map(|line| line.chars().map(String::from).collect())
        .collect();
    let cell = |r: usize, c: usize| (1 + r, 2 * c + 1);

    let (tr, tc) = cell(row, col);
    if pass_loc < IN_TAXI {
        cells[tr][tc] = colorize(&cells[tr][tc], YELLOW, false, true);
        let (pr, pc) = cell(LOCS[pass_loc].0, LOCS[pass_loc].1);
        cells[pr][pc] = colorize(&cells[pr][pc], BLUE, true, false);
    } else {
        let shown = if cells[tr][tc] == " " {
            "_".to_string()
        } else {
            cells[tr][tc].clone()
        };
        cells[tr][tc] = colorize(&shown, GREEN, false, true);
    }
    let (dr, dc) = cell(LOCS[dest].0, LOCS[dest].1);
    cells[dr][dc] = colorize(&cells[dr][dc], MAGENTA, false, false);

    let mut text = cells
        .iter()
        .map(|line| line.concat())
        .collect::<Vec<_>>()
        .join("\n");
    text.push('\n');
    match last_action {
        Some(action) => {
            text.push_str("  (");
            text.push_str(ACTION_NAMES[action]);
            text.push_str(")\n");
        }
        None => text.push('\n'),
    }
    Ok(text)
}
