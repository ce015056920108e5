"""Label DAgger iteration-1 episodes j in [a, b) exactly as train_imitation would (same seeds, the
iteration-0 weights acting greedily, hard target, ranking nodes)."""
import dataclasses
import sys

import torch

from oi.agents.deep.imitation import ImitationLoss
from oi.runners.checkpoint import load_checkpoint
from oi.runners.dagger import CollectSettings, collect_episode, episode_seed
from oi.runners.imitation import ImitationConfig, _new_model
from oi.runners.imitation_data import shard_path, write_shard

torch.set_num_threads(1)
out, a, b = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
config = ImitationConfig(ranking="nodes", seed=1234, houses=48, teacher_houses=64, dagger_iterations=1, epochs=10,
                         loss=ImitationLoss(value_coef=0.1))
run = config.run_config()
capped = dataclasses.replace(run, env_kwargs={**run.env_kwargs, "max_steps": config.max_steps})
teacher = config.teacher()
agent = config.agent_config()
model = _new_model(config, run)
model.load_state_dict(load_checkpoint(f"{out}/imitation/weights/iter-00.pt", expected_agent="oi")["model"])
model.eval()
settings = CollectSettings(mid_route_rate=config.mid_route_rate, switch_margin=config.loss.switch_margin,
                           teacher_share=config.teacher_share, greedy=config.greedy_rollouts, gamma=config.gamma)
for j in range(a, b):
    path = shard_path(f"{out}/imitation/data/iter-01", j)
    if path.is_file():
        continue
    rows, episode = collect_episode(capped, teacher, episode_seed(config.seed, 1, j), settings, model=model,
                                    agent=agent)
    write_shard(path, rows, episode)
    print(j, {k: episode[k] for k in ("steps", "classic_steps", "labels", "label_seconds", "departures")}, flush=True)
