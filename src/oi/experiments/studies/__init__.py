"""Studies beyond the paper's figures: deployment, the blocked world's exact answers, tasks of
other libraries, observations, the classic explorers, the learned explorer and its teacher."""
