//! Every preset value pinned, and the validation errors.

use agent_dqn::{ClipScope, DqnConfig, Encoder, Error, Exploration, Init, Loss};

#[test]
fn study_cartpole_is_table_2_1() {
    let expected = DqnConfig {
        hidden_layers: vec![512, 256, 64],
        dueling: false,
        encoder: Encoder::Flat,
        double_q: false,
        init: Init::GlorotUniform,
        loss: Loss::Mse,
        max_grad_norm: None,
        clip_scope: ClipScope::Global,
        learning_rate: 1e-3,
        adam_beta1: 0.9,
        adam_beta2: 0.999,
        adam_eps: 1e-7,
        learning_starts: 1000,
        train_freq: 1,
        gradient_steps: 1,
        target_update_interval: 100,
        tau: 1.0,
        batch_size: 64,
        gamma: 0.95,
        buffer_size: 2000,
        prioritized_replay: false,
        prioritized_replay_alpha: 0.6,
        prioritized_replay_beta0: 0.4,
        prioritized_replay_eps: 1e-6,
        exploration: Exploration::Multiplicative {
            start: 1.0,
            end: 0.001,
            decay: 0.995,
        },
        total_timesteps: 100_000,
        terminal_on_truncation: false,
        failure_reward: Some(-100.0),
        seed: 0,
    };
    assert_eq!(DqnConfig::study_cartpole(), expected);
    expected.validate().unwrap();
}

#[test]
fn stable_baselines2_defaults() {
    let expected = DqnConfig {
        hidden_layers: vec![64, 64],
        dueling: true,
        encoder: Encoder::Flat,
        double_q: true,
        init: Init::GlorotUniform,
        loss: Loss::Huber,
        max_grad_norm: Some(10.0),
        clip_scope: ClipScope::PerTensor,
        learning_rate: 5e-4,
        adam_beta1: 0.9,
        adam_beta2: 0.999,
        adam_eps: 1e-8,
        learning_starts: 1000,
        train_freq: 1,
        gradient_steps: 1,
        target_update_interval: 500,
        tau: 1.0,
        batch_size: 32,
        gamma: 0.99,
        buffer_size: 50_000,
        prioritized_replay: false,
        prioritized_replay_alpha: 0.6,
        prioritized_replay_beta0: 0.4,
        prioritized_replay_eps: 1e-6,
        exploration: Exploration::Linear {
            start: 1.0,
            end: 0.02,
            fraction: 0.1,
        },
        total_timesteps: 50_000,
        terminal_on_truncation: true,
        failure_reward: None,
        seed: 0,
    };
    assert_eq!(DqnConfig::stable_baselines2(), expected);
    expected.validate().unwrap();
}

#[test]
fn stable_baselines3_defaults() {
    let expected = DqnConfig {
        hidden_layers: vec![64, 64],
        dueling: false,
        encoder: Encoder::Flat,
        double_q: false,
        init: Init::TorchDefault,
        loss: Loss::Huber,
        max_grad_norm: Some(10.0),
        clip_scope: ClipScope::Global,
        learning_rate: 1e-4,
        adam_beta1: 0.9,
        adam_beta2: 0.999,
        adam_eps: 1e-8,
        learning_starts: 100,
        train_freq: 4,
        gradient_steps: 1,
        target_update_interval: 10_000,
        tau: 1.0,
        batch_size: 32,
        gamma: 0.99,
        buffer_size: 1_000_000,
        prioritized_replay: false,
        prioritized_replay_alpha: 0.6,
        prioritized_replay_beta0: 0.4,
        prioritized_replay_eps: 1e-6,
        exploration: Exploration::Linear {
            start: 1.0,
            end: 0.05,
            fraction: 0.1,
        },
        total_timesteps: 100_000,
        terminal_on_truncation: false,
        failure_reward: None,
        seed: 0,
    };
    assert_eq!(DqnConfig::stable_baselines3(), expected);
    assert_eq!(DqnConfig::default(), expected);
    expected.validate().unwrap();
}

#[test]
fn the_highway_recommendation_changes_the_study_preset_where_its_docs_say() {
    let ours = DqnConfig::highway_recommended();
    let study = DqnConfig::stable_baselines2();
    assert_eq!(ours.hidden_layers, vec![256, 256]);
    assert!(ours.dueling && ours.double_q && ours.prioritized_replay);
    assert_eq!((ours.gamma, ours.learning_rate), (0.99, 1e-4));
    assert_eq!((ours.batch_size, ours.target_update_interval), (64, 1000));
    assert!(!ours.terminal_on_truncation && study.terminal_on_truncation);
    assert_eq!(
        ours.exploration,
        Exploration::Linear {
            start: 1.0,
            end: 0.05,
            fraction: 0.3
        }
    );
    assert_eq!((ours.loss, ours.init), (study.loss, study.init));
}

#[test]
fn config_round_trips_through_json() {
    for config in [
        DqnConfig::study_cartpole(),
        DqnConfig::stable_baselines2(),
        DqnConfig::stable_baselines3(),
        DqnConfig::highway_recommended(),
    ] {
        config.validate().unwrap();
        let json = serde_json::to_string(&config).unwrap();
        let back: DqnConfig = serde_json::from_str(&json).unwrap();
        assert_eq!(back, config);
    }
}

fn field_error(config: DqnConfig) -> (&'static str, String) {
    match config.validate() {
        Err(Error::Config { field, allowed, .. }) => (field, allowed),
        other => panic!("expected a config error, got {other:?}"),
    }
}

#[test]
fn validation_names_the_field_and_the_allowed_values() {
    let base = DqnConfig::study_cartpole;
    let cases: Vec<(DqnConfig, &str, &str)> = vec![
        (
            DqnConfig {
                batch_size: 0,
                ..base()
            },
            "batch_size",
            ">= 1",
        ),
        (
            DqnConfig {
                gamma: 1.5,
                ..base()
            },
            "gamma",
            "[0, 1]",
        ),
        (
            DqnConfig {
                gamma: -0.1,
                ..base()
            },
            "gamma",
            "[0, 1]",
        ),
        (
            DqnConfig {
                learning_rate: 0.0,
                ..base()
            },
            "learning_rate",
            "> 0",
        ),
        (DqnConfig { tau: 0.0, ..base() }, "tau", "(0, 1]"),
        (
            DqnConfig {
                buffer_size: 0,
                ..base()
            },
            "buffer_size",
            ">= 1",
        ),
        (
            DqnConfig {
                train_freq: 0,
                ..base()
            },
            "train_freq",
            ">= 1",
        ),
        (
            DqnConfig {
                gradient_steps: 0,
                ..base()
            },
            "gradient_steps",
            ">= 1",
        ),
        (
            DqnConfig {
                target_update_interval: 0,
                ..base()
            },
            "target_update_interval",
            ">= 1",
        ),
        (
            DqnConfig {
                adam_beta1: 1.0,
                ..base()
            },
            "adam_beta1",
            "[0, 1)",
        ),
        (
            DqnConfig {
                max_grad_norm: Some(-1.0),
                ..base()
            },
            "max_grad_norm",
            "> 0",
        ),
        (
            DqnConfig {
                hidden_layers: vec![64, 0],
                ..base()
            },
            "hidden_layers",
            ">= 1",
        ),
        (
            DqnConfig {
                prioritized_replay_beta0: 2.0,
                ..base()
            },
            "prioritized_replay_beta0",
            "[0, 1]",
        ),
        (
            DqnConfig {
                exploration: Exploration::Linear {
                    start: 1.0,
                    end: 0.05,
                    fraction: 0.0,
                },
                ..base()
            },
            "exploration",
            "fraction in (0, 1]",
        ),
        (
            DqnConfig {
                exploration: Exploration::Multiplicative {
                    start: 0.1,
                    end: 0.5,
                    decay: 0.99,
                },
                ..base()
            },
            "exploration",
            "end <= start",
        ),
        (
            DqnConfig {
                total_timesteps: 0,
                ..base()
            },
            "total_timesteps",
            ">= 1",
        ),
    ];
    for (config, field, allowed) in cases {
        let (got_field, got_allowed) = field_error(config);
        assert_eq!(got_field, field);
        assert!(got_allowed.contains(allowed), "{field}: {got_allowed}");
    }
    let message = DqnConfig {
        batch_size: 0,
        ..base()
    }
    .validate()
    .unwrap_err()
    .to_string();
    assert_eq!(
        message,
        "invalid config field `batch_size` = 0: allowed values are integers >= 1"
    );
}
