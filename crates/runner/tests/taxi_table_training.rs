//! The study's Taxi run trained on the env's table gives what training on the env gives:
//! the same episodes, the same Q-table and the same draws, bit for bit.

use agent_tabular::{QLearning, QLearningConfig, QTable, TableStepped};
use env_taxi::{Taxi, TaxiConfig};
use rl_core::rand::Rng as _;
use rl_core::rng_from_seed;

#[test]
fn training_on_the_table_is_training_on_the_env() {
    let episodes = 1_500;
    let config = QLearningConfig::study_taxi();
    let mut env = Taxi::new(TaxiConfig::default());
    let mut table = TableStepped::new(Taxi::new(TaxiConfig::default())).unwrap();
    let (mut rng_env, mut rng_table) = (rng_from_seed(11), rng_from_seed(11));
    let mut on_env = QLearning::new(config.clone(), QTable::zeros(500, 6, "Taxi-v3"));
    let mut on_table = QLearning::new(config, QTable::zeros(500, 6, "Taxi-v3"));
    for episode in 0..episodes {
        let seed = (episode == 0).then_some(11);
        let a = on_env.train_episode(&mut env, seed, &mut rng_env).unwrap();
        let b = on_table
            .train_episode_on_table(&mut table, seed, &mut rng_table)
            .unwrap();
        assert_eq!(a.length, b.length, "episode {episode}");
        assert_eq!(a.episode_return.to_bits(), b.episode_return.to_bits());
        assert_eq!(a.max_delta.to_bits(), b.max_delta.to_bits());
        assert_eq!(a.epsilon.to_bits(), b.epsilon.to_bits());
        assert_eq!(table.state(), env.state(), "episode {episode}");
    }
    assert_eq!(on_env.steps_done(), on_table.steps_done());
    let bits =
        |l: &QLearning| -> Vec<u64> { l.table().values().iter().map(|v| v.to_bits()).collect() };
    assert_eq!(bits(&on_env), bits(&on_table));
    // Both generators were drawn from as often: their next numbers agree.
    assert_eq!(rng_env.next_u64(), rng_table.next_u64());
}

#[test]
fn rainy_or_fickle_taxi_is_not_stepped_on_its_table() {
    for config in [
        TaxiConfig {
            is_rainy: true,
            fickle_passenger: false,
        },
        TaxiConfig {
            is_rainy: false,
            fickle_passenger: true,
        },
    ] {
        assert!(TableStepped::new(Taxi::new(config)).is_err(), "{config:?}");
    }
}
