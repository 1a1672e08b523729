//! DQN, Double DQN and dueling networks on candle, with the study's and stable-baselines' presets.
