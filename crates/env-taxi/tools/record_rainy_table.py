"""Record data/golden/taxi_v4_rainy_table.json from Gymnasium's Taxi-v4 with is_rainy=True.

Same shape as taxi_v3_table.json, except that each transitions[s][a] is the
list of [probability, next_state, reward, terminated] in Gymnasium's P order.
Run with a Python that has gymnasium==1.4.0:

    python crates/env-taxi/tools/record_rainy_table.py data/golden/taxi_v4_rainy_table.json
"""

import json
import sys

import gymnasium as gym
import numpy as np

env = gym.make("Taxi-v4", is_rainy=True, render_mode="ansi").unwrapped
transitions = [
    [
        [[float(p), int(s), float(r), bool(t)] for p, s, r, t in env.P[state][action]]
        for action in range(6)
    ]
    for state in range(500)
]
initial = [int(s) for s in np.flatnonzero(env.initial_state_distrib)]
examples = [328, 454, 0, 499, 77, 16, 97, 250]
decodes, renders, masks = {}, {}, {}
for state in examples:
    decodes[str(state)] = [int(x) for x in env.decode(state)]
    env.s, env.lastaction = state, None
    renders[str(state)] = env.render()
    masks[str(state)] = [int(x) for x in env.action_mask(state)]

doc = {
    "meta": {"gymnasium": gym.__version__},
    "about": "transitions[s][a] = [[probability, next_state, reward, terminated], ...] in P order; "
    "Taxi-v4 with is_rainy=True, fickle_passenger=False",
    "config": {"is_rainy": True, "fickle_passenger": False},
    "transitions": transitions,
    "initial_states": initial,
    "decode_examples": decodes,
    "ansi_render": renders,
    "action_mask": masks,
}
with open(sys.argv[1], "w") as f:
    json.dump(doc, f, separators=(",", ":"))
