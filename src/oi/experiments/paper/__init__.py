"""The paper's experiments: Table I and Fig. 3, Fig. 4, Fig. 6, and the Four-Rooms problems they run."""
