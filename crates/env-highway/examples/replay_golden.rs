//! Replays highway golden traces given on the command line and reports the first divergence of each.
//!
//! `cargo run --release -p env-highway --example replay_golden -- data/golden/highway_*.json`

use env_highway::golden::{recognises, replay};

fn main() {
    let mut failed = false;
    for path in std::env::args().skip(1) {
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                println!("{path}: cannot read: {e}");
                failed = true;
                continue;
            }
        };
        let doc: serde_json::Value = match serde_json::from_str(&text) {
            Ok(d) => d,
            Err(e) => {
                println!("{path}: not JSON: {e}");
                failed = true;
                continue;
            }
        };
        if !recognises(&doc) {
            println!("{path}: not a highway trace, skipped");
            continue;
        }
        match replay(&doc) {
            Ok(r) => match r.divergence {
                None => println!("{path}: ok, {} values checked", r.checked),
                Some(d) => {
                    println!("{path}: DIVERGES at {d} ({} values checked)", r.checked);
                    failed = true;
                }
            },
            Err(e) => {
                println!("{path}: error: {e}");
                failed = true;
            }
        }
    }
    std::process::exit(i32::from(failed));
}
