# Fig. 6's async learning rate for AC at a reduced size (issue 16 item 4): A3C, 16
# workers, 10 episodes per worker on the small map, one seed per point.
#
#   oi sweep file docs/sweeps/fig6_rates_ac.yaml
#
# learning_rate is per A2C update: each of the 16 A3C workers steps with learning_rate / 16
# (oi.agents.deep.config.effective_optimizer), so the grid spans 2.5e-4 / 32 to 2.5e-4 / 4 per worker (the
# paper-size run of 2026-12-15 used 2e-5 per worker). The score of a point is the mean length
# of each worker's first 10 episodes (the area under Fig. 6's curve).
# Run on 2026-12-18 (docs/results/fig6_rates.json): 517.9 at 2.5e-4, 568.6 at 1.25e-4, 574.0 at
# 5e-4; at 1e-3 AC collapsed (988.5 over its first 104 episodes, stopped there).
experiment: exploration
name: fig6-rates-ac
agent: ac
seeds: 1
seed: 0
cpus_per_trial: 16
max_failures: 1
settings:
  map_name: small
  mode: async
  workers: 16
  episodes_per_worker: 10
  max_episode_steps: 1000
grid:
  learning_rate: [1.25e-4, 2.5e-4, 5.0e-4, 1.0e-3]
