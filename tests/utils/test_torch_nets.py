"""Torch helpers (oi.utils.torch_nets): seeded construction, weights-only loading."""

import pytest

from oi.errors import ConfigError
from oi.utils.torch_nets import load_weights_only, seeded

torch = pytest.importorskip("torch")


def test_seeded_builds_the_same_weights_for_a_seed_and_leaves_the_callers_draws_alone():
    torch.manual_seed(123)
    expected_next = torch.rand(3)
    torch.manual_seed(123)
    a = seeded(lambda: torch.nn.Linear(4, 2), 7)
    b = seeded(lambda: torch.nn.Linear(4, 2), 7)
    c = seeded(lambda: torch.nn.Linear(4, 2), 8)
    torch.testing.assert_close(torch.rand(3), expected_next)  # the global generator was restored
    torch.testing.assert_close(a.weight, b.weight)
    assert not torch.allclose(a.weight, c.weight)


def test_load_weights_only_reads_tensors_and_names_a_missing_file(tmp_path):
    path = tmp_path / "w.pt"
    torch.save({"w": torch.ones(2)}, path)
    assert load_weights_only(path, "test net", "a test")["w"].tolist() == [1.0, 1.0]
    with pytest.raises(ConfigError, match=r"test net '.*absent\.pt': no such file \(expected a test\)"):
        load_weights_only(tmp_path / "absent.pt", "test net", "a test")
