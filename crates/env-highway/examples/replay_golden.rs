//! Replays highway golden traces given on the command line and reports the first divergence of each.
//!
//! `cargo run --release -p env-highway --example replay_golden -- data/golden/highway_*.json`

use env_highway::golden::{recognises, replay};
use serde_json::Value;

/// The largest absolute difference between numeric leaves of two documents of one shape.
fn max_abs_diff(a: &Value, b: &Value) -> f64 {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            (x.as_f64().unwrap_or(f64::NAN) - y.as_f64().unwrap_or(f64::NAN)).abs()
        }
        (Value::Array(x), Value::Array(y)) => x
            .iter()
            .zip(y)
            .map(|(p, q)| max_abs_diff(p, q))
            .fold(0.0, f64::max),
        (Value::Object(x), Value::Object(y)) => x
            .iter()
            .filter_map(|(k, p)| y.get(k).map(|q| max_abs_diff(p, q)))
            .fold(0.0, f64::max),
        _ => 0.0,
    }
}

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
                None => println!(
                    "{path}: ok, {} values checked, largest difference {:.1e}",
                    r.checked,
                    max_abs_diff(&doc, &r.emitted)
                ),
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
