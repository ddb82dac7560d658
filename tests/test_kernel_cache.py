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


def _copy_of_package(tmp_path, monkeypatch):
    """The package's sources copied to ``tmp_path/pkg``, which ``kernel_cache`` then hashes, and a
    numba cache holding one file, made consistent with them."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    for src in kernel_cache.PACKAGE.glob("*.py"):
        (pkg / src.name).write_bytes(src.read_bytes())
    monkeypatch.setattr(kernel_cache, "PACKAGE", pkg)
    cache = tmp_path / "cache"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    kernel_cache.ensure_consistent()
    (cache / "kernels.sampled_step-1.py311.nbc").write_text("compiled")
    return pkg, cache / "kernels.sampled_step-1.py311.nbc"


def _edit(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_an_edit_to_a_module_compiled_into_the_kernels_purges_the_cache(tmp_path, monkeypatch):
    pkg, cached = _copy_of_package(tmp_path, monkeypatch)
    _edit(pkg / "law.py", "def law_into(", "def law_into(  ")      # law_into is compiled into kernels.py's steps
    kernel_cache.ensure_consistent()
    assert not cached.exists()


def test_an_edit_to_a_constant_a_kernel_reads_purges_the_cache(tmp_path, monkeypatch):
    # record.py has no kernel, but kernels.py's steps write the record's columns at offsets numba
    # froze from record.REC_* when it compiled them
    pkg, cached = _copy_of_package(tmp_path, monkeypatch)
    _edit(pkg / "record.py", '("t", 1)', '("t", 2)')
    kernel_cache.ensure_consistent()
    assert not cached.exists()


def test_an_edit_to_a_plant_keeps_the_cache(tmp_path, monkeypatch):
    # jsbsim_plant.py runs in Python between the kernels' calls: nothing of it is compiled
    pkg, cached = _copy_of_package(tmp_path, monkeypatch)
    _edit(pkg / "jsbsim_plant.py", "class JSBSimPlant", "class  JSBSimPlant")
    kernel_cache.ensure_consistent()
    assert cached.exists()


def test_an_edit_to_the_campaigns_keeps_the_cache(tmp_path, monkeypatch):
    pkg, cached = _copy_of_package(tmp_path, monkeypatch)
    _edit(pkg / "campaign.py", "def ", "def  ")
    kernel_cache.ensure_consistent()
    assert cached.exists()


def test_a_cache_without_kernels_is_told_at_a_terminal(tmp_path, monkeypatch, capsys):
    import sys
    from jsbadapt.cli import _compiling_note
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert kernel_cache.compiled() is False
    _compiling_note("fly")
    assert capsys.readouterr().err == "jsbadapt fly: compiling the law first (after an install or an update, about 40 s)\n"
    (tmp_path / "x" / "law.law_into-2.py311.nbi").parent.mkdir()
    (tmp_path / "x" / "law.law_into-2.py311.nbi").write_text("compiled")
    assert kernel_cache.compiled() is True
    _compiling_note("fly")
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "empty"))
    _compiling_note("fly")                          # not a terminal: nothing said
    assert capsys.readouterr().err == ""
