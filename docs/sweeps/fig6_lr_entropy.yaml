# Fig. 6's learning rate and entropy weight, for A3C at the paper's size (16 workers).
#
#   oi sweep file docs/sweeps/fig6_lr_entropy.yaml --backend ray --address HEAD:6379
#
# One Ray Tune trial per grid point (6 points), each training its 2 seeds one after the
# other on 16 CPUs; the score of a point is the mean episode length over every worker's
# episodes (the area under Fig. 6's curve), with a 95% bootstrap interval over its seeds.
# Started again after an interruption, the sweep resumes where it stopped.
experiment: exploration
name: fig6-lr-entropy
agent: ac                  # the agent that collapsed at A2C's settings; oi for Option-Interruption
seeds: 2
seed: 0
cpus_per_trial: 16         # a trial's 16 A3C workers, one core each
max_failures: 1
settings:
  map_name: small
  mode: async
  workers: 16
  episodes_per_worker: 30
  max_episode_steps: 1000
# learning_rate, like adam_beta1/2, is per A2C update in every mode: each of the 16 A3C workers
# steps with learning_rate / 16 and Adam's decays ** (1/16) (oi.agents.deep.config.effective_optimizer).
grid:
  learning_rate: [2.5e-4, 5.0e-4, 1.0e-3]   # per A3C worker 2.5e-4 / 16 up to 2.5e-4 / 4
  entropy_coef: [0.01, 0.05]
