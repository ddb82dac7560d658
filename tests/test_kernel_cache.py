"""numba's cache is keyed by each file's timestamp, not by its callees': the package purges it
when its sources change."""

from jsbadapt import kernel_cache


def test_stale_kernel_cache_is_purged(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    (tmp_path / "runner.sampled_step-1.py311.nbi").write_text("old")
    kernel_cache.ensure_consistent()
    assert not (tmp_path / "runner.sampled_step-1.py311.nbi").exists()
    assert (tmp_path / kernel_cache.STAMP).read_text() == kernel_cache.sources_digest()
    (tmp_path / "law.law_into-2.py311.nbc").write_text("current")
    kernel_cache.ensure_consistent()               # the sources have not changed: the cache stays
    assert (tmp_path / "law.law_into-2.py311.nbc").exists()
    (tmp_path / kernel_cache.STAMP).write_text("another digest")
    kernel_cache.ensure_consistent()
    assert not (tmp_path / "law.law_into-2.py311.nbc").exists()
