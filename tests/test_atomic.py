"""proactive.atomic: a file appears whole under its name, or not at all."""

from __future__ import annotations

import numpy as np
import pytest

from proactive.atomic import TEMPORARY, atomic_path


def test_the_file_appears_when_the_block_ends(tmp_path):
    out = tmp_path / "a.npz"
    with atomic_path(out) as tmp:
        assert tmp.parent == tmp_path and tmp.suffix == ".npz" and tmp.name.startswith(".")
        assert tmp.match(TEMPORARY)
        np.savez(tmp, x=np.arange(3))  # a writer that goes by the suffix adds none
        assert not out.exists()
    assert np.array_equal(np.load(out)["x"], np.arange(3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.npz"]


def test_a_failed_block_leaves_the_old_file_and_no_temporary(tmp_path):
    out = tmp_path / "page.html"
    out.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert out.read_text() == "old" and sorted(tmp_path.iterdir()) == [out]
