"""Label teacher episodes j in [a, b) of iteration 0 exactly as train_imitation would (same seeds)."""
import dataclasses
import sys

import torch

from oi.runners.dagger import CollectSettings, collect_episode, episode_seed
from oi.runners.imitation import ImitationConfig
from oi.runners.imitation_data import shard_path, write_shard

torch.set_num_threads(1)
out, a, b = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
config = ImitationConfig(ranking="nodes", seed=1234)
run = config.run_config()
capped = dataclasses.replace(run, env_kwargs={**run.env_kwargs, "max_steps": config.max_steps})
teacher = config.teacher()
settings = CollectSettings(mid_route_rate=config.mid_route_rate, switch_margin=config.loss.switch_margin,
                           teacher_share=1.0, greedy=config.greedy_rollouts, gamma=config.gamma)
for j in range(a, b):
    path = shard_path(f"{out}/imitation/data/iter-00", j)
    if path.is_file():
        continue
    rows, episode = collect_episode(capped, teacher, episode_seed(config.seed, 0, j), settings)
    write_shard(path, rows, episode)
    print(j, {k: episode[k] for k in ("steps", "classic_steps", "labels", "label_seconds", "departures",
                                       "interruptions")}, flush=True)
