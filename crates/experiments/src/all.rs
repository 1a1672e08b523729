//! `reproduce all`: every experiment of the study, then `REPORT.md` with the study's figures
//! beside ours, every check, the files written, wall times and step rates.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Result;
use serde_json::Value;

use runner::cartpole::{self, CartPoleMetrics};
use runner::highway::{self, metrics::HighwayMetrics, output::common_measures_table};
use runner::intersection::{self, IntersectionMetrics};
use runner::narrate::{Narrator, say};
use runner::planner::{self, PlannerMetrics};
use runner::report::{Check, Summary, create_run_dir, write_atomic, write_json};
use runner::scenarios::{self, ScenariosMetrics};
use runner::taxi::{self, TaxiMetrics};

/// Options of `reproduce all`: the parent folder of the runs and the shared settings.
#[derive(Debug, Clone, clap::Args)]
pub struct AllArgs {
    /// The parent folder; each experiment writes `<out>/<name>/`.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Seed of every experiment.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Evaluation episodes per agent (per seed for the highway runs); default 100, and
    /// 300 per seed for highway-best.
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Training seeds of the highway runs.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
}

/// Evaluation episodes per agent unless `--eval-episodes` says otherwise.
pub const DEFAULT_EVAL_EPISODES: usize = 100;

/// One experiment's result, typed.
#[derive(Debug, Clone)]
pub enum Part {
    /// `reproduce taxi`.
    Taxi(Summary<TaxiMetrics>),
    /// `reproduce cartpole`.
    CartPole(Summary<CartPoleMetrics>),
    /// `reproduce highway`: the study's three highway runs by name.
    Highway(Summary<BTreeMap<String, HighwayMetrics>>),
    /// `reproduce highway-best`.
    HighwayBest(Box<Summary<HighwayMetrics>>),
    /// `reproduce highway-planner`.
    HighwayPlanner(Summary<PlannerMetrics>),
    /// `reproduce scenarios`.
    Scenarios(Box<Summary<ScenariosMetrics>>),
    /// `reproduce intersection-best`.
    IntersectionBest(Box<Summary<IntersectionMetrics>>),
}

/// The names of the study's three highway runs, in the order of its Table 3.1 (the
/// order of the run table, `highway::runs::runs`).
fn study_highway_runs() -> Vec<&'static str> {
    highway::runs::runs().iter().map(|r| r.name).collect()
}

impl Part {
    /// The experiment's name (its run folder under the report).
    pub fn name(&self) -> &'static str {
        match self {
            Part::Taxi(_) => "taxi",
            Part::CartPole(_) => "cartpole",
            Part::Highway(_) => "highway",
            Part::HighwayBest(_) => "highway-best",
            Part::HighwayPlanner(_) => "highway-planner",
            Part::Scenarios(_) => "scenarios",
            Part::IntersectionBest(_) => "intersection-best",
        }
    }

    /// The summary with its metrics as JSON.
    pub fn to_value(&self) -> Result<Summary<Value>> {
        match self {
            Part::Taxi(s) => s.to_value(),
            Part::CartPole(s) => s.to_value(),
            Part::Highway(s) => s.to_value(),
            Part::HighwayBest(s) => s.to_value(),
            Part::HighwayPlanner(s) => s.to_value(),
            Part::Scenarios(s) => s.to_value(),
            Part::IntersectionBest(s) => s.to_value(),
        }
    }

    fn passed(&self) -> bool {
        self.checks().iter().all(|c| c.ok)
    }

    fn checks(&self) -> &[Check] {
        match self {
            Part::Taxi(s) => &s.checks,
            Part::CartPole(s) => &s.checks,
            Part::Highway(s) => &s.checks,
            Part::HighwayBest(s) => &s.checks,
            Part::HighwayPlanner(s) => &s.checks,
            Part::Scenarios(s) => &s.checks,
            Part::IntersectionBest(s) => &s.checks,
        }
    }

    fn wall_seconds(&self) -> f64 {
        match self {
            Part::Taxi(s) => s.wall_seconds,
            Part::CartPole(s) => s.wall_seconds,
            Part::Highway(s) => s.wall_seconds,
            Part::HighwayBest(s) => s.wall_seconds,
            Part::HighwayPlanner(s) => s.wall_seconds,
            Part::Scenarios(s) => s.wall_seconds,
            Part::IntersectionBest(s) => s.wall_seconds,
        }
    }

    /// Training steps per second, one figure per run.
    fn step_rates(&self) -> String {
        match self {
            Part::Taxi(s) => format!("{:.0}", s.metrics.train_steps_per_second),
            Part::CartPole(s) => format!("{:.0}", s.metrics.train_steps_per_second),
            Part::Highway(s) => study_highway_runs()
                .into_iter()
                .map(|run| {
                    s.metrics
                        .get(run)
                        .map_or("-".into(), |m| format!("{:.0}", m.train_steps_per_second))
                })
                .collect::<Vec<_>>()
                .join(" / "),
            Part::HighwayBest(s) => format!("{:.0}", s.metrics.train_steps_per_second),
            Part::IntersectionBest(s) => format!("{:.0}", s.metrics.labels_per_second()),
            // It trains nothing.
            Part::HighwayPlanner(_) | Part::Scenarios(_) => "-".into(),
        }
    }
}

/// Runs taxi, cartpole, the three highway runs, highway-best, highway-planner, the
/// scenarios and intersection-best, and writes the report.
pub fn run(args: &AllArgs, narrator: &dyn Narrator) -> Result<Summary<BTreeMap<String, Value>>> {
    let started = Instant::now();
    let highway_args = |name: &str| highway::HighwayOptions {
        seed: args.seed,
        seeds: args.seeds,
        eval_episodes: args.eval_episodes,
        ..highway::HighwayOptions::new(args.out.join(name))
    };
    // A count out of range is refused before the first experiment, not hours into the run.
    for run in highway::runs::all_runs() {
        highway::HighwayPlan::new(&run, &highway_args(run.name))?;
    }
    let _lock = create_run_dir(&args.out)?;
    let mut done = Vec::new();
    done.push(Part::Taxi(taxi::run(
        &taxi::TaxiOptions {
            seed: args.seed,
            eval_episodes: args.eval_episodes.unwrap_or(DEFAULT_EVAL_EPISODES),
            ..taxi::TaxiOptions::new(args.out.join("taxi"))
        },
        narrator,
    )?));
    say!(narrator);
    done.push(Part::CartPole(cartpole::run(
        &cartpole::CartPoleOptions {
            seed: args.seed,
            eval_episodes: args.eval_episodes.unwrap_or(DEFAULT_EVAL_EPISODES),
            ..cartpole::CartPoleOptions::new(args.out.join("cartpole"))
        },
        narrator,
    )?));
    say!(narrator);
    done.push(Part::Highway(highway::run_all(
        &highway_args("highway"),
        narrator,
    )?));
    say!(narrator);
    done.push(Part::HighwayBest(Box::new(highway::run(
        &highway::runs::best(),
        &highway_args("highway-best"),
        narrator,
    )?)));
    say!(narrator);
    // As many episodes as the highway runs evaluate per agent: one set per training seed.
    done.push(Part::HighwayPlanner(planner::run(
        &planner::PlannerOptions {
            seed: args.seed,
            episodes: (args.eval_episodes.unwrap_or(DEFAULT_EVAL_EPISODES) as u64)
                .saturating_mul(args.seeds)
                .max(1),
            ..planner::PlannerOptions::new(args.out.join("highway-planner"))
        },
        narrator,
    )?));
    say!(narrator);
    done.push(Part::Scenarios(Box::new(scenarios::run(
        &scenarios::ScenariosOptions {
            seed: args.seed,
            ..scenarios::ScenariosOptions::new(args.out.join("scenarios"))
        },
        narrator,
    )?)));
    say!(narrator);
    done.push(Part::IntersectionBest(Box::new(intersection::run(
        &intersection::IntersectionOptions {
            seed: args.seed,
            seeds: args.seeds,
            eval_episodes: args
                .eval_episodes
                .map_or(intersection::DEFAULT_EVAL_EPISODES, |n| n as u64),
            ..intersection::IntersectionOptions::new(args.out.join("intersection-best"))
        },
        narrator,
    )?)));

    let wall_seconds = started.elapsed().as_secs_f64();
    let report = render(&args.out, &done, wall_seconds);
    let path = args.out.join("REPORT.md");
    write_atomic(&path, report.as_bytes())?;
    let parts = done
        .iter()
        .map(|p| Ok((p.name(), p.to_value()?)))
        .collect::<Result<Vec<_>>>()?;
    let summary = Summary::combine("all", &parts, wall_seconds);
    write_json(&args.out.join("summary.json"), &summary)?;
    say!(
        narrator,
        "\n{}: {} of {} experiments passed every check ({:.1} min); the report is {}",
        if summary.passed { "PASSED" } else { "FAILED" },
        done.iter().filter(|p| p.passed()).count(),
        done.len(),
        wall_seconds / 60.0,
        path.display()
    );
    Ok(summary)
}

fn values(list: &[f64]) -> String {
    let list: Vec<String> = list.iter().map(|v| format!("{v:.2}")).collect();
    format!("[{}]", list.join(", "))
}

/// The files of a run folder, relative to the report.
fn files(out: &Path, name: &str) -> String {
    let dir = out.join(name);
    let mut found: Vec<String> = std::fs::read_dir(&dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok())
                // Hidden files (the run's lock) are not results.
                .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                .map(|e| {
                    let file = e.file_name().to_string_lossy().into_owned();
                    let slash = if e.path().is_dir() { "/" } else { "" };
                    format!("[`{name}/{file}{slash}`]({name}/{file})")
                })
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found.join(", ")
}

/// Embeds the picture at `path` (relative to the report), so that a reader sees it beside
/// the tables rather than behind a link.
fn figure(r: &mut String, alt: &str, path: &str) {
    let _ = writeln!(r, "\n![{alt}]({path})");
}

fn checks(out: &mut String, checks: &[Check]) {
    out.push_str("| check | value | bound | held | why |\n| --- | --- | --- | --- | --- |\n");
    for c in checks {
        let value = c.value.map_or("missing".into(), |v| format!("{v:.4}"));
        let _ = writeln!(
            out,
            "| `{}` | {value} | {} | {} | {} |",
            c.name,
            c.threshold,
            if c.ok { "yes" } else { "**no**" },
            c.reason
        );
    }
}

fn render_taxi(r: &mut String, m: &TaxiMetrics) {
    r.push_str("Tables 1.2 and 1.3 of the study beside this run.\n\n| figure | study | ours |\n| --- | --- | --- |\n");
    let _ = writeln!(
        r,
        "| Q-values of state 328 | {} | {} (exact optimum {}) |",
        values(&taxi::STUDY_Q_VALUES_STATE_328),
        values(&m.q_values_state_328),
        values(&m.optimal_q_values_state_328)
    );
    let (q, random) = (&m.q_agent, &m.random_agent);
    for (label, ours, study) in [
        (
            "Q-agent penalties per episode",
            q.penalties_per_episode,
            taxi::STUDY_Q_AGENT[0],
        ),
        (
            "Q-agent timesteps per trip",
            q.timesteps_per_trip,
            taxi::STUDY_Q_AGENT[1],
        ),
        (
            "Q-agent reward per move",
            q.rewards_per_move,
            taxi::STUDY_Q_AGENT[2],
        ),
        (
            "random penalties per episode",
            random.penalties_per_episode,
            taxi::STUDY_RANDOM_AGENT[0],
        ),
        (
            "random timesteps per trip",
            random.timesteps_per_trip,
            taxi::STUDY_RANDOM_AGENT[1],
        ),
        (
            "random reward per move",
            random.rewards_per_move,
            taxi::STUDY_RANDOM_AGENT[2],
        ),
    ] {
        let _ = writeln!(r, "| {label} | {study} | {ours:.2} |");
    }
    figure(
        r,
        "The return of each training episode, with its moving average",
        "taxi/reward_curve.svg",
    );
}

fn render_cartpole(r: &mut String, m: &CartPoleMetrics) {
    r.push_str("Table 2.1's DQN; the study reports high reward consistently after about 300 episodes of 1000.\n\n| figure | study | ours |\n| --- | --- | --- |\n");
    let _ = writeln!(
        r,
        "| greedy return over {} fresh episodes | solved (>= 475) | {:.1} ± {:.1} |",
        m.eval_episodes, m.eval_mean_return, m.eval_std_return
    );
    let _ = writeln!(
        r,
        "| training stopped at episode | 1000 | {} |",
        m.stopped_at_episode.map_or("-".into(), |e| e.to_string())
    );
    figure(
        r,
        "The return of each training episode, with its moving average",
        "cartpole/reward_curve.svg",
    );
}

fn render_highway(r: &mut String, runs: &BTreeMap<String, HighwayMetrics>) {
    r.push_str("Figure 3.3.1 and the study's discussion: Double DQN reaches a higher return sooner than DQN; the reshaped reward scores highest but sometimes crawls. Every agent is also measured in highway-v0's default reward, the common measure.\n\n");
    let table: Vec<(&str, &HighwayMetrics)> = study_highway_runs()
        .into_iter()
        .filter_map(|name| runs.get(name).map(|m| (name, m)))
        .collect();
    r.push_str(&common_measures_table(&table));
    if let Some(ddqn) = runs.get("highway-ddqn") {
        let (random, idle) = (&ddqn.baselines.random, &ddqn.baselines.idle);
        let _ = writeln!(
            r,
            "| random policy | - | {:.2} | | {:.3} | {:.2} | | |\n| always IDLE | - | {:.2} | | {:.3} | {:.2} | | |",
            random.mean_return,
            random.crash_rate,
            random.mean_speed,
            idle.mean_return,
            idle.crash_rate,
            idle.mean_speed,
        );
    }
    figure(
        r,
        "The mean return of the three runs over training, with the spread across seeds",
        "highway/reward_curves.svg",
    );
}

fn render_best(
    r: &mut String,
    m: &HighwayMetrics,
    planner: Option<&PlannerMetrics>,
    attention: bool,
) {
    r.push_str("A network that learned from the planner (`highway::runs::best`: imitation with data aggregation), measured against its goals on highway-v0's default config and reward, fresh evaluation seeds.\n\n| figure | goal | ours |\n| --- | --- | --- |\n");
    let rows = [
        (
            "crash rate, no shield",
            m.eval_default_reward.crash_rate,
            "<= 0.02",
            3,
        ),
        (
            "mean speed [m/s]",
            m.eval_default_reward.mean_speed,
            ">= 26",
            2,
        ),
        (
            "return, default reward",
            m.eval_default_reward.mean_return,
            ">= 35.5 (34, and 90% of the planner's 39.49)",
            2,
        ),
        (
            "crash rate, with the shield",
            m.eval_default_reward_shielded.crash_rate,
            "<= 0.003",
            3,
        ),
        (
            "mean speed lost to the shield [m/s]",
            m.shielded_speed_drop,
            "<= 0.5",
            2,
        ),
        (
            "shield interventions (share of decisions)",
            m.shield_intervention_rate,
            "",
            3,
        ),
    ];
    for (label, value, goal, digits) in rows {
        let _ = writeln!(r, "| {label} | {goal} | {value:.digits$} |");
    }
    r.push_str("\nSide by side (mean return / crash rate / mean speed [m/s]; the planner over its own evaluation episodes):\n\n| policy | episodes | return | crash rate | speed |\n| --- | --- | --- | --- | --- |\n");
    let mut side = Vec::new();
    if let Some(p) = planner {
        side.push((
            format!(
                "planner, {} env steps per decision",
                p.largest_budget.budget
            ),
            p.largest_budget.eval,
        ));
    }
    side.push(("the learned network".into(), m.eval_default_reward));
    side.push((
        "the learned network with the shield".into(),
        m.eval_default_reward_shielded,
    ));
    if let Some(slower) = m.baselines.slower {
        side.push(("always SLOWER".into(), slower));
    }
    side.push(("always IDLE".into(), m.baselines.idle));
    side.push(("random".into(), m.baselines.random));
    for (name, e) in side {
        let _ = writeln!(
            r,
            "| {name} | {} | {:.2} | {:.3} | {:.2} |",
            e.episodes, e.mean_return, e.crash_rate, e.mean_speed
        );
    }
    r.push_str("\nPer training seed, the network alone:\n\n");
    r.push_str(&highway::output::per_seed_table(m));
    figure(
        r,
        "The return of each training episode, per seed",
        "highway-best/reward_curve.svg",
    );
    figure(
        r,
        "One evaluation episode of the network alone",
        "highway-best/episode.gif",
    );
    figure(
        r,
        "The same episode with the shield",
        "highway-best/episode_shielded.gif",
    );
    if attention {
        figure(
            r,
            "Where the network looks: a line from the ego to each vehicle per attention head, as thick as the weight",
            "highway-best/attention.png",
        );
    }
}

fn render_planner(r: &mut String, m: &PlannerMetrics) {
    r.push_str("The tree-search planner of `highway-planner` on copies of the env: it knows the scene's exact future, so this is the reference of what the simulator allows, not a baseline for agents of the observation.\n\n");
    r.push_str(&planner::table(m));
}

fn render_scenarios(r: &mut String, m: &ScenariosMetrics) {
    r.push_str("highway-env's other scenarios, beyond the study: uniform random actions, always IDLE and the planner on copies of each env (which carry its generator, so a plan sees the future the env will draw).\n\n");
    r.push_str(&scenarios::table(m));
}

fn render_intersection(r: &mut String, m: &IntersectionMetrics, attention: bool) {
    r.push_str("A network that reads intersection-v0's vehicles as a set (ego-attention), taught by the planner (imitation with data aggregation), measured against its goals on the env's default dynamics and reward, fresh evaluation seeds, beside its teacher and the fixed policies on the same episodes.\n\n| figure | goal | ours |\n| --- | --- | --- |\n");
    let arrival = m.eval.arrival_rate.unwrap_or(0.0);
    let _ = writeln!(r, "| arrival rate | >= 0.90 | {arrival:.3} |");
    let _ = writeln!(
        r,
        "| arrival rate over the planner's | >= 0.95 | {:.3} |",
        m.arrival_share_of_planner
    );
    let _ = writeln!(
        r,
        "| crash rate | <= 0.03 | {:.3} |\n",
        m.eval.eval.crash_rate
    );
    r.push_str(&intersection::table(m));
    figure(
        r,
        "One evaluation episode of the first seed's network",
        "intersection-best/episode.gif",
    );
    if attention {
        figure(
            r,
            "Where the network looks: a line from the ego to each vehicle per attention head, as thick as the weight",
            "intersection-best/attention.png",
        );
    }
}

fn render(out: &Path, done: &[Part], wall_seconds: f64) -> String {
    let mut r = String::new();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let _ = writeln!(
        r,
        "# Reproduction report\n\nWritten by `cargo xtask reproduce all`: every experiment of \"An Independent \
         Study of Reinforcement Learning and Autonomous Driving\", checked against `data/expected/`. \
         {} of {} experiments passed every check; {:.1} min of wall time on {cores} cores.\n",
        done.iter().filter(|p| p.passed()).count(),
        done.len(),
        wall_seconds / 60.0
    );
    r.push_str(
        "| experiment | passed | wall time [s] | training steps/s |\n| --- | --- | --- | --- |\n",
    );
    for part in done {
        let _ = writeln!(
            r,
            "| {} | {} | {:.2} | {} |",
            part.name(),
            if part.passed() { "yes" } else { "**no**" },
            part.wall_seconds(),
            part.step_rates()
        );
    }
    r.push_str(
        "\nStep rates count environment steps with their gradient updates, over all threads \
         (the highway runs train their seeds in parallel). The study's highway-env ran at 3-4 \
         steps/s, so 50,000 steps took most of a day.\n",
    );

    let planner = done.iter().find_map(|p| match p {
        Part::HighwayPlanner(s) => Some(&s.metrics),
        _ => None,
    });
    for part in done {
        let _ = writeln!(r, "\n## {}\n", part.name());
        match part {
            Part::Taxi(s) => render_taxi(&mut r, &s.metrics),
            Part::CartPole(s) => render_cartpole(&mut r, &s.metrics),
            Part::Highway(s) => render_highway(&mut r, &s.metrics),
            Part::HighwayBest(s) => {
                let attention = out
                    .join("highway-best")
                    .join(runner::highway::output::ATTENTION_PICTURE)
                    .exists();
                render_best(&mut r, &s.metrics, planner, attention)
            }
            Part::HighwayPlanner(s) => render_planner(&mut r, &s.metrics),
            Part::Scenarios(s) => render_scenarios(&mut r, &s.metrics),
            Part::IntersectionBest(s) => {
                let attention = out
                    .join("intersection-best")
                    .join(runner::highway::output::ATTENTION_PICTURE)
                    .exists();
                render_intersection(&mut r, &s.metrics, attention)
            }
        }
        r.push('\n');
        checks(&mut r, part.checks());
        let _ = writeln!(r, "\nFiles: {}", files(out, part.name()));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary<M>(name: &str, ok: bool, metrics: M) -> Summary<M> {
        Summary {
            experiment: name.into(),
            passed: ok,
            checks: vec![Check {
                name: "eval.crash_rate".into(),
                value: Some(0.25),
                threshold: "<= 0.1".into(),
                ok,
                reason: "the reason".into(),
            }],
            wall_seconds: 12.0,
            metrics,
        }
    }

    #[test]
    fn the_report_lists_every_experiment_its_checks_and_the_failures() {
        let mut taxi = TaxiMetrics {
            q_values_state_328: vec![2.5, 5.25],
            train_steps_per_second: 3.0e7,
            ..Default::default()
        };
        taxi.q_agent.timesteps_per_trip = 13.18;
        let mut best = HighwayMetrics::default();
        best.eval_default_reward.crash_rate = 0.25;
        let done = vec![
            Part::Taxi(summary("taxi", true, taxi)),
            Part::HighwayBest(Box::new(summary("highway-best", false, best))),
        ];
        let text = render(Path::new("/nonexistent"), &done, 90.0);
        assert!(text.contains("1 of 2 experiments passed"), "{text}");
        assert!(text.contains("| taxi | yes | 12.00 | 30000000 |"), "{text}");
        assert!(
            text.contains("[2.50, 5.25]") && text.contains("| 13.18 |"),
            "{text}"
        );
        assert!(
            text.contains("| crash rate, no shield | <= 0.02 | 0.250 |"),
            "{text}"
        );
        // Without the planner's part, the side-by-side table starts at the learned network.
        assert!(!text.contains("| planner,"), "{text}");
        assert!(
            text.contains("| the learned network | 0 | 0.00 | 0.250 |"),
            "{text}"
        );
        assert!(text.contains("| **no** | the reason |"), "{text}");
        assert_eq!(text.matches("\n## ").count(), 2);
        // The attention picture is shown when the run drew one.
        assert!(!text.contains("attention.png"), "{text}");
        let out = std::env::temp_dir().join(format!("report-attention-{}", std::process::id()));
        std::fs::create_dir_all(out.join("highway-best")).unwrap();
        std::fs::write(out.join("highway-best").join("attention.png"), b"").unwrap();
        let text = render(&out, &done, 90.0);
        assert!(text.contains("](highway-best/attention.png)"), "{text}");
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn the_highway_section_reads_each_run_by_name() {
        let mut runs = BTreeMap::new();
        for (i, name) in study_highway_runs().into_iter().enumerate() {
            let mut m = HighwayMetrics {
                train_steps_per_second: 1000.0 * (i + 1) as f64,
                ..Default::default()
            };
            m.eval.mean_return = 20.0 + i as f64;
            runs.insert(name.to_string(), m);
        }
        let done = vec![Part::Highway(summary("highway", true, runs))];
        let text = render(Path::new("/nonexistent"), &done, 1.0);
        assert!(text.contains("| 1000 / 2000 / 3000 |"), "{text}");
        assert!(text.contains("| highway-ddqn | 0 | 21.00 |"), "{text}");
    }

    #[test]
    fn the_report_embeds_each_experiment_s_figures_beside_its_tables() {
        let done = vec![
            Part::Taxi(summary("taxi", true, TaxiMetrics::default())),
            Part::CartPole(summary("cartpole", true, CartPoleMetrics::default())),
            Part::Highway(summary("highway", true, BTreeMap::new())),
            Part::HighwayBest(Box::new(summary(
                "highway-best",
                true,
                HighwayMetrics::default(),
            ))),
        ];
        let text = render(Path::new("/nonexistent"), &done, 1.0);
        let sections: Vec<&str> = text.split("\n## ").skip(1).collect();
        let expected: [(&str, &[&str]); 4] = [
            ("taxi", &["taxi/reward_curve.svg"]),
            ("cartpole", &["cartpole/reward_curve.svg"]),
            ("highway", &["highway/reward_curves.svg"]),
            (
                "highway-best",
                &[
                    "highway-best/reward_curve.svg",
                    "highway-best/episode.gif",
                    "highway-best/episode_shielded.gif",
                ],
            ),
        ];
        assert_eq!(sections.len(), expected.len());
        for (section, (name, figures)) in sections.iter().zip(expected) {
            assert!(section.starts_with(&format!("{name}\n")), "{section}");
            // An image line, `![alt](path)`, above the section's checks.
            let checks = section.find("| check |").unwrap();
            for path in figures {
                let embed = section
                    .lines()
                    .position(|l| l.starts_with("![") && l.ends_with(&format!("]({path})")));
                assert!(embed.is_some(), "{path} is not embedded in {section}");
                assert!(section.find(&format!("]({path})")).unwrap() < checks);
            }
        }
    }
}
