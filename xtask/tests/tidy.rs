//! The invariants `ARCHITECTURE.md` states, as a test: which crate may depend on which,
//! what `rl-core` and `xtask` stay free of, and the habits every file keeps. It lives with
//! the workspace's tooling, as it reads the whole workspace and depends on nothing.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The workspace's own crates.
const INTERNAL: &[&str] = &[
    "rl-core",
    "rl-io",
    "vec-env",
    "env-taxi",
    "env-cartpole",
    "env-highway",
    "agent-tabular",
    "agent-dqn",
    "replay-buffer",
    "safety-shield",
    "highway-planner",
    "runner",
    // Three leaves, last: nothing may depend on them. The command line ...
    "experiments",
    // ... the Python binding (a cdylib) ...
    "rl-driving-py",
    // ... and a test tool.
    "fuzz-harness",
];

/// The internal crates each crate may depend on (`runner` composes them all).
fn allowed(krate: &str) -> &'static [&'static str] {
    match krate {
        "rl-core" | "rl-io" => &[],
        // The vector-env contract stands on the env contract alone.
        "vec-env" => &["rl-core"],
        "env-taxi" | "env-cartpole" | "env-highway" => &["rl-core", "rl-io", "vec-env"],
        "replay-buffer" => &["rl-core"],
        "agent-tabular" | "agent-dqn" => &["rl-core", "rl-io", "replay-buffer"],
        "safety-shield" | "highway-planner" => &["rl-core", "env-highway"],
        // Every crate but the leaves, which nothing depends on.
        "runner" => &INTERNAL[..INTERNAL.len() - 4],
        // The command line: the runner's experiments (and rl-io's error, which it prints).
        "experiments" => &["runner", "rl-io"],
        // The environments, the DQN agent for playing saved agents, and the runner for
        // training one seed from Python: the binding converts at the boundary and calls
        // them.
        "rl-driving-py" => &[
            "rl-core",
            "rl-io",
            "vec-env",
            "env-taxi",
            "env-cartpole",
            "env-highway",
            "agent-dqn",
            "runner",
        ],
        "fuzz-harness" => &[
            "rl-core",
            "rl-io",
            "vec-env",
            "env-taxi",
            "env-cartpole",
            "env-highway",
            "agent-tabular",
            "agent-dqn",
        ],
        other => {
            panic!("crate `{other}` has no entry in the tidy test: add its allowed dependencies")
        }
    }
}

/// The dependency names of the `[dependencies]` table of a manifest (not dev-dependencies).
fn dependencies(manifest: &str) -> Vec<String> {
    let mut in_table = false;
    let mut names = Vec::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            in_table = line == "[dependencies]";
            continue;
        }
        if in_table && !line.is_empty() && !line.starts_with('#') {
            let name = line.split(['=', '.', ' ']).next().unwrap_or_default();
            names.push(name.to_string());
        }
    }
    names
}

fn manifests() -> BTreeMap<String, String> {
    let mut found = BTreeMap::new();
    for entry in std::fs::read_dir(workspace().join("crates")).unwrap() {
        let dir = entry.unwrap().path();
        let manifest = dir.join("Cargo.toml");
        if manifest.exists() {
            let name = dir.file_name().unwrap().to_string_lossy().into_owned();
            found.insert(name, std::fs::read_to_string(manifest).unwrap());
        }
    }
    found
}

#[test]
fn crates_depend_only_on_the_crates_the_architecture_allows() {
    let manifests = manifests();
    assert!(manifests.len() >= INTERNAL.len(), "{:?}", manifests.keys());
    for (krate, manifest) in &manifests {
        for dep in dependencies(manifest) {
            if INTERNAL.contains(&dep.as_str()) {
                assert!(
                    allowed(krate).contains(&dep.as_str()),
                    "`{krate}` depends on `{dep}`, which ARCHITECTURE.md does not allow"
                );
            }
        }
        assert!(
            manifest.contains("[lints]\nworkspace = true"),
            "`{krate}` does not take the workspace's lints"
        );
    }
}

#[test]
fn the_floor_stays_light() {
    let manifests = manifests();
    let core: Vec<String> = dependencies(&manifests["rl-core"]);
    assert_eq!(
        core,
        ["rand", "rand_chacha", "thiserror"],
        "rl-core's dependencies"
    );
    let xtask = std::fs::read_to_string(workspace().join("xtask/Cargo.toml")).unwrap();
    assert!(dependencies(&xtask).is_empty(), "xtask depends on nothing");
    for file in rust_files(&workspace().join("crates/rl-core")) {
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            !text.contains("std::fs") && !text.contains("std::io::Write"),
            "{} does IO; rl-core does none",
            file.display()
        );
    }
    for (krate, manifest) in &manifests {
        if krate != "agent-dqn" {
            assert!(
                !dependencies(manifest)
                    .iter()
                    .any(|d| d.starts_with("candle")),
                "`{krate}` depends on candle; only agent-dqn may, for its test oracle"
            );
        }
    }
}

#[test]
fn only_the_command_line_parses_arguments_draws_bars_and_prints() {
    for (krate, manifest) in &manifests() {
        if krate != "experiments" {
            for dep in dependencies(manifest) {
                assert!(
                    dep != "clap" && dep != "indicatif",
                    "`{krate}` depends on {dep}; only the command line (experiments) may: a \
                     library takes plain options and tells a caller's Narrator"
                );
            }
        }
    }
    // Spelled in parts, so that this file does not match itself.
    let printers = [["print", "ln!("].concat(), ["eprint", "ln!("].concat()];
    let printing: Vec<String> = code_files()
        .into_iter()
        .filter(|(name, _)| {
            name.starts_with("crates/")
                && name.contains("/src/")
                && !name.starts_with("crates/experiments/")
                // A test-only fault point says where it aborts the process, just before.
                && name != "crates/rl-io/src/fault.rs"
        })
        .filter(|(_, text)| printers.iter().any(|p| text.contains(p.as_str())))
        .map(|(name, _)| name)
        .collect();
    assert!(
        printing.is_empty(),
        "libraries that print instead of telling a Narrator or logging: {printing:?}"
    );
}

#[test]
fn only_the_vector_env_crate_threads_envs() {
    for (krate, manifest) in &manifests() {
        if krate != "vec-env" {
            assert!(
                !dependencies(manifest).iter().any(|d| d == "rayon"),
                "`{krate}` depends on rayon; stepping envs on threads is vec-env's (VecEnv)"
            );
        }
    }
}

fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy();
            if path.is_dir() {
                if name != "target" && !name.starts_with('.') {
                    stack.push(path);
                }
            } else if name.ends_with(".rs") {
                files.push(path);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_rust_file_opens_with_a_line_saying_what_it_is_for() {
    let root = workspace();
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "fuzz"] {
        files.extend(rust_files(&root.join(dir)));
    }
    assert!(files.len() > 50, "found only {} files", files.len());
    let missing: Vec<String> = files
        .iter()
        .filter(|f| {
            !std::fs::read_to_string(f)
                .unwrap()
                .trim_start()
                .starts_with("//!")
        })
        .map(|f| f.strip_prefix(&root).unwrap_or(f).display().to_string())
        .collect();
    assert!(missing.is_empty(), "no `//!` line: {missing:?}");
}

#[test]
fn the_dependency_reader_sees_what_the_manifests_say() {
    let manifest = "[package]\nname = \"x\"\n[dependencies]\nrl-core.workspace = true\npng = { workspace = true }\n# a comment\n[dev-dependencies]\ncriterion.workspace = true\n";
    assert_eq!(dependencies(manifest), ["rl-core", "png"]);
}

/// The files under the workspace's code folders, relative to the root, with their text.
fn code_files() -> Vec<(String, String)> {
    let root = workspace();
    ["crates", "xtask", "fuzz"]
        .iter()
        .flat_map(|dir| rust_files(&root.join(dir)))
        .map(|f| {
            let name = f.strip_prefix(&root).unwrap().display().to_string();
            (name, std::fs::read_to_string(&f).unwrap())
        })
        .collect()
}

#[test]
fn there_is_one_episode_loop_and_it_lives_in_the_floor() {
    // Spelled in parts, so that this file is not a home itself.
    let loop_fn = ["fn ", "play_episode"].concat();
    let homes: Vec<String> = code_files()
        .into_iter()
        .filter(|(_, text)| {
            text.contains(&format!("{loop_fn}<")) || text.contains(&format!("{loop_fn}_with<"))
        })
        .map(|(name, _)| name)
        .collect();
    assert_eq!(homes, ["crates/rl-core/src/episode.rs"]);
}

#[test]
fn only_rl_io_writes_files() {
    // Spelled in parts, so that this file does not match itself.
    let writers = [
        ["fs::", "write("].concat(),
        ["File::", "create("].concat(),
        ["OpenOptions::", "new("].concat(),
    ];
    // `rl_io::AtomicFile::create` is rl-io's own; a plain `File::create` is not.
    let writes = |code: &str| {
        writers.iter().any(|w| {
            code.match_indices(w.as_str())
                .any(|(i, _)| !code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_'))
        })
    };
    let offenders: Vec<String> = code_files()
        .into_iter()
        .filter(|(name, _)| {
            name.starts_with("crates/")
                && name.contains("/src/")
                // rl-io is where files are written; the fuzz harness lays out the scratch
                // files it feeds the readers, a test tool's inputs, not results.
                && !name.starts_with("crates/rl-io/")
                && !name.starts_with("crates/fuzz-harness/")
        })
        // Unit tests may write the damaged files they read back.
        .filter(|(_, text)| writes(text.split("#[cfg(test)]").next().unwrap_or_default()))
        .map(|(name, _)| name)
        .collect();
    assert!(
        offenders.is_empty(),
        "files written outside rl-io: {offenders:?}"
    );
    assert!(writes("let f = std::fs::File::create(p);") && !writes("AtomicFile::create(p)"));
}

#[test]
fn golden_replays_compare_through_rl_core_s_one_comparer() {
    // A `Divergence` built anywhere else is a second comparer, with its own counting.
    let root = workspace();
    let home = root.join("crates/rl-core/src/golden.rs");
    // This file names what it looks for.
    let this = root.join("xtask/tests/tidy.rs");
    let mut files = Vec::new();
    for dir in ["crates", "xtask", "fuzz"] {
        files.extend(rust_files(&root.join(dir)));
    }
    assert!(files.contains(&home), "rl-core's golden.rs moved");
    let builders: Vec<String> = files
        .iter()
        .filter(|f| **f != home && **f != this)
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            text.contains("Divergence {") || text.contains("struct Checker")
        })
        .map(|f| f.strip_prefix(&root).unwrap_or(f).display().to_string())
        .collect();
    assert!(
        builders.is_empty(),
        "these build their own golden divergence instead of using rl_core::golden::Comparer: {builders:?}"
    );
}

/// The modules a Rust source's `crate::` paths name (`crate::road::X`, `crate::{a, b::c}`),
/// among `known`.
fn crate_paths(text: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    let ident = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
            .collect()
    };
    let mut found = BTreeSet::new();
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let body = &group[..group.find('}').unwrap_or(group.len())];
            found.extend(body.split(',').map(ident));
        } else {
            found.insert(ident(rest));
        }
    }
    found.retain(|m| known.contains(m));
    found
}

#[test]
fn env_highway_s_modules_build_on_each_other_without_a_circle() {
    let src = workspace().join("crates/env-highway/src");
    let module_of = |file: &Path| -> String {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        first.trim_end_matches(".rs").to_string()
    };
    let files = rust_files(&src);
    let known: BTreeSet<String> = files
        .iter()
        .map(|f| module_of(f))
        .filter(|m| m != "lib")
        .collect();
    let mut uses: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in &files {
        let module = module_of(file);
        if module == "lib" || file.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap();
        // A module's unit tests may reach above it; its code may not.
        let code = text
            .split("#[cfg(test)]\nmod tests")
            .next()
            .unwrap_or_default();
        let mut named = crate_paths(code, &known);
        named.remove(&module);
        uses.entry(module).or_default().extend(named);
    }
    assert!(uses.len() > 15, "found only {:?}", uses.keys());
    // Depth-first search for a path back to where it started.
    fn circle(
        at: &str,
        uses: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|m| m == at) {
            let mut c = path[k..].to_vec();
            c.push(at.to_string());
            return Some(c);
        }
        if done.contains(at) {
            return None;
        }
        path.push(at.to_string());
        for next in uses.get(at).into_iter().flatten() {
            if let Some(c) = circle(next, uses, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(at.to_string());
        None
    }
    let mut done = BTreeSet::new();
    for module in uses.keys() {
        let found = circle(module, &uses, &mut Vec::new(), &mut done);
        assert!(
            found.is_none(),
            "env-highway's modules import each other in a circle: {}",
            found.unwrap().join(" -> ")
        );
    }
    // The reader sees both forms of a path, and a circle where there is one.
    let known: BTreeSet<String> = ["a", "b", "c"].map(String::from).into();
    assert_eq!(
        crate_paths("use crate::{a::X, b};\nlet y = crate::c::f();", &known),
        known
    );
}
