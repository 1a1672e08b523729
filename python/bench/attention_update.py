"""The ego-attention DQN update in PyTorch, on one thread: the peer of agent-dqn's criterion bench.

The network is rl-agents' ego-attention Q-network as its highway config sizes it (Leurent and
Mercat 2019; ``EgoAttentionNetwork``: embeddings [64, 64] for the ego and the others, 2 heads
over 64 features, the presence feature as the mask, a [64, 64] decoder to 5 action values),
written here in PyTorch. One update is what agent-dqn's ``update ego_attention ...`` bench
runs: a batch of 64 transitions of 15 vehicles x 7 features, Double DQN targets (the online
net picks the next action, a target copy values it), mean squared error on the taken
actions, one Adam step at 5e-4. It prints the median and range of the milliseconds per update
over ``--repeats`` windows. With ``--rl-agents DIR`` (a checkout of rl-agents, whose
``rl_agents/agents/common/models.py`` and ``rl_agents/configuration.py`` are all it imports)
it times rl-agents' own ``EgoAttentionNetwork`` in the same update too.

    python python/bench/attention_update.py --rl-agents ../rl-agents

Needs torch; compare with ``cargo bench -p agent-dqn --bench update -- ego_attention`` run
beside it.
"""

import argparse
import copy
import itertools
import statistics
import sys
import time

import torch
from torch import nn


def mlp(widths: list[int], relu_last: bool) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(itertools.pairwise(widths)):
        layers.append(nn.Linear(a, b))
        if relu_last or i + 2 < len(widths):
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class EgoAttentionQ(nn.Module):
    """Q-values of rows of vehicles, the ego first, through ego attention."""

    def __init__(
        self, features: int, embed: list[int], heads: int, decoder: list[int], actions: int
    ):
        super().__init__()
        size = embed[-1]
        self.heads = heads
        self.ego = mlp([features, *embed], relu_last=True)
        self.others = mlp([features, *embed], relu_last=True)
        self.value = nn.Linear(size, size, bias=False)
        self.key = nn.Linear(size, size, bias=False)
        self.query = nn.Linear(size, size, bias=False)
        self.combine = nn.Linear(size, size, bias=False)
        self.decoder = mlp([size, *decoder, actions], relu_last=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        batch, n, _ = x.shape
        absent = (x[:, :, 0] < 0.5).view(batch, 1, 1, n)
        ego = self.ego(x[:, 0])
        every = torch.cat([ego.unsqueeze(1), self.others(x[:, 1:])], dim=1)
        size = ego.shape[-1]
        d = size // self.heads

        def split(t: torch.Tensor) -> torch.Tensor:
            return t.view(batch, -1, self.heads, d).transpose(1, 2)

        q, k, v = split(self.query(ego)), split(self.key(every)), split(self.value(every))
        scores = (q @ k.transpose(-2, -1)) / d**0.5
        weights = torch.softmax(scores.masked_fill(absent, -1e9), dim=-1)
        heads = (weights @ v).transpose(1, 2).reshape(batch, size)
        return self.decoder((self.combine(heads) + ego) / 2)


def rl_agents_network(checkout: str, features: int, actions: int) -> nn.Module:
    """rl-agents' ``EgoAttentionNetwork`` with its highway config (ego_attention.json)."""
    sys.path.insert(0, checkout)
    from rl_agents.agents.common.models import EgoAttentionNetwork

    mlp = {"type": "MultiLayerPerceptron", "layers": [64, 64], "reshape": False, "in": features}
    return EgoAttentionNetwork(
        {
            "in": features,
            "out": actions,
            "presence_feature_idx": 0,
            "embedding_layer": dict(mlp),
            "others_embedding_layer": dict(mlp),
            "self_attention_layer": None,
            "attention_layer": {"type": "EgoAttention", "feature_size": 64, "heads": 2},
            "output_layer": {"type": "MultiLayerPerceptron", "layers": [64, 64], "reshape": False},
        }
    )


def time_updates(
    online: nn.Module, args: argparse.Namespace, features: int, actions: int
) -> list[float]:
    """Milliseconds per update of each window."""
    target = copy.deepcopy(online)
    optimizer = torch.optim.Adam(online.parameters(), lr=5e-4)

    def batch() -> tuple[torch.Tensor, ...]:
        obs = torch.rand(args.batch, args.vehicles, features) * 2 - 1
        obs[:, :, 0] = (torch.rand(args.batch, args.vehicles) < 0.8).float()
        obs[:, 0, 0] = 1.0
        next_obs = obs + 0.01
        action = torch.randint(actions, (args.batch,))
        reward = torch.rand(args.batch)
        done = (torch.rand(args.batch) < 0.05).float()
        return obs, action, reward, next_obs, done

    data = [batch() for _ in range(8)]

    def update(i: int) -> None:
        obs, action, reward, next_obs, done = data[i % len(data)]
        with torch.no_grad():
            best = online(next_obs).argmax(dim=1, keepdim=True)
            value = target(next_obs).gather(1, best).squeeze(1)
            y = reward + 0.99 * (1 - done) * value
        q = online(obs).gather(1, action.unsqueeze(1)).squeeze(1)
        loss = nn.functional.mse_loss(q, y)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    for i in range(30):
        update(i)
    windows = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        for i in range(args.updates):
            update(i)
        windows.append((time.perf_counter() - start) / args.updates * 1e3)
    return windows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--vehicles", type=int, default=15)
    parser.add_argument("--updates", type=int, default=300, help="updates per window")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rl-agents", help="a checkout of rl-agents, to time its module too")
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    features, actions = 7, 5
    nets = {"this module": EgoAttentionQ(features, [64, 64], 2, [64, 64], actions)}
    if args.rl_agents:
        nets["rl-agents' EgoAttentionNetwork"] = rl_agents_network(
            args.rl_agents, features, actions
        )
    print(f"torch {torch.__version__}, 1 thread, batch {args.batch} of {args.vehicles} vehicles:")
    for name, net in nets.items():
        params = sum(p.numel() for p in net.parameters())
        windows = time_updates(net, args, features, actions)
        print(
            f"  {name} ({params} parameters): {statistics.median(windows):.3f} ms per update "
            f"(range {min(windows):.3f}-{max(windows):.3f})"
        )


if __name__ == "__main__":
    main()
