# Learning per frame of A3C with 4 environments per process (issue 16 item 2), the same
# reduced size and score as docs/sweeps/fig6_rates_ac.yaml at its chosen rate 2.5e-4: 16
# environments stepped by 4 processes, each applying one update from its 4 segments
# (--envs-per-worker 4, at learning_rate / 4 per update). Compare its score with the
# 1-environment-per-worker point of fig6_rates_ac.yaml at 2.5e-4 (docs/results/fig6_rates.json).
#
#   oi sweep file docs/sweeps/fig6_envs4_ac.yaml
experiment: exploration
name: fig6-envs4-ac
agent: ac
seeds: 1
seed: 0
cpus_per_trial: 16
max_failures: 1
settings:
  map_name: small
  mode: async
  workers: 16
  envs_per_worker: 4
  episodes_per_worker: 10
  max_episode_steps: 1000
grid:
  learning_rate: [2.5e-4]
