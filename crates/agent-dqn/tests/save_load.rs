//! Saving and loading models: round trips, and refusals that say why.

use agent_dqn::{
    CONFIG_FILE, Dqn, DqnConfig, Error, GreedyPolicy, Transition, WEIGHTS_FILE, load_network,
};
use rl_core::{Policy, rng_from_seed};
use std::path::PathBuf;

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("agent-dqn-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn trained_agent(config: DqnConfig, obs_dim: usize) -> Dqn {
    let mut agent = Dqn::new(config, obs_dim, 3).unwrap();
    let mut rng = rng_from_seed(1);
    for k in 0..80 {
        let obs: Vec<f32> = (0..obs_dim).map(|j| ((k + j) % 5) as f32 / 5.0).collect();
        agent
            .observe(
                Transition {
                    obs: &obs,
                    action: k % 3,
                    reward: 1.0,
                    next_obs: &obs,
                    terminated: k % 9 == 0,
                    truncated: false,
                },
                &mut rng,
            )
            .unwrap();
    }
    agent
}

fn small(dueling: bool) -> DqnConfig {
    DqnConfig {
        hidden_layers: vec![8, 6],
        dueling,
        learning_starts: 10,
        batch_size: 8,
        ..DqnConfig::stable_baselines2()
    }
}

#[test]
fn save_and_load_round_trip_gives_identical_q_values() {
    for dueling in [false, true] {
        let agent = trained_agent(small(dueling), 4);
        assert!(agent.updates() > 0);
        let dir = scratch_dir(&format!("round-trip-{dueling}"));
        agent.save(&dir).unwrap();
        assert!(dir.join(WEIGHTS_FILE).exists() && dir.join(CONFIG_FILE).exists());
        assert!(!dir.join(format!("{WEIGHTS_FILE}.tmp")).exists());

        let loaded = Dqn::load(&dir).unwrap();
        assert_eq!(loaded.config(), agent.config());
        assert_eq!(loaded.network().params(), agent.network().params());
        let obs = [0.1, -0.4, 0.7, 0.2];
        assert_eq!(
            loaded.q_values(&obs).unwrap(),
            agent.q_values(&obs).unwrap()
        );

        let mut policy = GreedyPolicy::new(load_network(&dir).unwrap());
        let mut rng = rng_from_seed(0);
        assert_eq!(policy.act(&obs, &mut rng), agent.greedy(&obs).unwrap());
        assert_eq!(
            policy.act(&obs.to_vec(), &mut rng),
            agent.greedy(&obs).unwrap()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn loading_another_shape_is_refused() {
    let dir = scratch_dir("shape");
    trained_agent(small(false), 4).save(&dir).unwrap();

    // The agent checks the saved shape first.
    let mut wider = Dqn::new(
        DqnConfig {
            hidden_layers: vec![8, 7],
            ..small(false)
        },
        4,
        3,
    )
    .unwrap();
    let err = wider.load_weights(&dir).unwrap_err();
    assert_eq!(
        err.to_string(),
        "saved network shape 4-8-6-3 differs from the expected 4-8-7-3"
    );

    // The weights file alone is checked tensor by tensor.
    let mut net = wider.network().clone();
    let before = net.params().to_vec();
    let err = net.load_safetensors(&dir.join(WEIGHTS_FILE)).unwrap_err();
    match &err {
        Error::ShapeMismatch {
            name,
            expected,
            found,
        } => {
            assert_eq!(name, "q.1.weight");
            assert_eq!(expected, &[7, 8]);
            assert_eq!(found, &[6, 8]);
        }
        other => panic!("expected a shape mismatch, got {other}"),
    }
    assert!(
        err.to_string()
            .contains("[6, 8] in the file, but the network expects [7, 8]")
    );
    assert_eq!(
        net.params(),
        before,
        "a refused load leaves the network unchanged"
    );

    // A dueling network needs tensors a plain one does not have.
    let mut dueling = Dqn::new(small(true), 4, 3).unwrap().network().clone();
    let err = dueling
        .load_safetensors(&dir.join(WEIGHTS_FILE))
        .unwrap_err();
    assert!(
        matches!(err, Error::MissingTensor { ref name, .. } if name == "advantage.0.weight"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn corrupt_and_truncated_files_are_refused() {
    let dir = scratch_dir("corrupt");
    let agent = trained_agent(small(false), 4);
    agent.save(&dir).unwrap();
    let weights = dir.join(WEIGHTS_FILE);
    let bytes = std::fs::read(&weights).unwrap();
    std::fs::write(&weights, &bytes[..bytes.len() / 2]).unwrap();
    let err = Dqn::load(&dir).unwrap_err();
    assert!(
        err.to_string().contains("not a valid safetensors file"),
        "{err}"
    );
    std::fs::write(&weights, b"garbage").unwrap();
    assert!(matches!(Dqn::load(&dir), Err(Error::Format { .. })));

    std::fs::write(dir.join(CONFIG_FILE), "{\"format\": 3}").unwrap();
    let err = Dqn::load(&dir).unwrap_err();
    assert!(err.to_string().contains("not a saved DQN config"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(matches!(Dqn::load(&dir), Err(Error::Io { .. })));
}

/// A resumed run continues exactly as the uninterrupted one.
#[test]
fn checkpoint_resumes_training_exactly() {
    for prioritized_replay in [false, true] {
        let config = DqnConfig {
            prioritized_replay,
            ..small(true)
        };
        let mut agent = trained_agent(config, 4);
        let mut rng = rng_from_seed(5);
        let dir = scratch_dir(&format!("checkpoint-{prioritized_replay}"));
        agent.save_checkpoint(&dir, &rng).unwrap();
        let (mut resumed, mut resumed_rng) = Dqn::load_checkpoint(&dir).unwrap();
        assert_eq!(resumed.steps(), agent.steps());
        assert_eq!(resumed.updates(), agent.updates());
        assert_eq!(resumed.epsilon(), agent.epsilon());
        for _ in 0..20 {
            let obs = [0.3, 0.1, -0.2, 0.5];
            let a = agent.act(&obs, &mut rng).unwrap();
            let b = resumed.act(&obs, &mut resumed_rng).unwrap();
            assert_eq!(a, b);
            agent
                .observe(
                    Transition {
                        obs: &obs,
                        action: a,
                        reward: 0.5,
                        next_obs: &obs,
                        terminated: false,
                        truncated: false,
                    },
                    &mut rng,
                )
                .unwrap();
            resumed
                .observe(
                    Transition {
                        obs: &obs,
                        action: b,
                        reward: 0.5,
                        next_obs: &obs,
                        terminated: false,
                        truncated: false,
                    },
                    &mut resumed_rng,
                )
                .unwrap();
        }
        assert_eq!(resumed.network().params(), agent.network().params());
        assert_eq!(
            resumed.target_network().params(),
            agent.target_network().params()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
