"""vmfer.plugins() and vmfer.describe(): what `vmfer plugins` and
`vmfer describe` print, with the program's search path."""

import os
import subprocess
import sys

import pytest

import vmfer
from conftest import SAMPLERS, built


def program(*args, env=None):
    return subprocess.run([built("VMFER_EXE"), *args], capture_output=True,
                          text=True, env=env)


def program_plugins(*args):
    """(kind, id, version, library) of each plugin `vmfer plugins` lists."""
    rows = []
    for line in program("plugins", *args).stdout.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[0] in ("env", "algorithm", "sampler"):
            rows.append(tuple(parts))
    return rows


def test_plugins_list_what_the_program_lists():
    mine = [(p.kind, p.id, p.version, p.library) for p in vmfer.plugins()]
    assert mine == program_plugins()
    ids = {p.id: p for p in vmfer.plugins()}
    for s in SAMPLERS:
        assert ids[s].kind == "sampler"
        assert os.path.dirname(ids[s].library) == vmfer.builtin_dir()
    assert ids["td3"].kind == "algorithm" and ids["pendulum"].kind == "env"
    # offers and needs as the program prints them
    out = program("plugins").stdout
    for p in vmfer.plugins():
        for f in p.offers:
            assert "offers " in out and f in out


def test_builtin_dir_is_found_next_to_the_module():
    here = os.path.dirname(os.path.abspath(vmfer._vmfer.__file__))
    build = os.path.normpath(os.path.join(here, "..", ".."))
    assert vmfer.builtin_dir() == os.path.join(build, "lib", "vmfer", "plugins")
    assert vmfer.search_path()[0] == vmfer.builtin_dir()


def test_describe_gives_the_schema():
    d = vmfer.describe("per")
    assert d["kind"] == "sampler" and d["id"] == "per"
    names = [p["name"] for p in d["params"]]
    assert names[:4] == ["alpha", "beta0", "beta_anneal", "eps"]
    alpha = d["params"][0]
    assert alpha["type"] == "float" and alpha["default"] == 0.6
    assert alpha["min"] == 0.0 and alpha["max"] > alpha["min"]
    # type and default as `vmfer describe per` prints them
    out = program("describe", "per").stdout
    for p in d["params"]:
        line = next(l for l in out.splitlines() if l.split()[:1] == [p["name"]])
        assert p["type_text"] in line and p["default_text"] in line
    vmf = vmfer.describe("vmf-uncertainty")
    ip = next(p for p in vmf["params"] if p["name"] == "initial_priority")
    assert ip["type"] == "choice" and ip["choices"] == ["one", "max"]
    assert [p["name"] for p in vmfer.describe("run")["params"]][0] == "seed"


def test_describe_unknown_id_has_the_programs_message():
    with pytest.raises(vmfer.ConfigError) as e:
        vmfer.describe("pr")
    mine = str(e.value)
    theirs = program("describe", "pr").stderr
    assert mine.startswith("no plugin 'pr'") and mine in theirs
    assert isinstance(e.value, ValueError)


def probe_library():
    """A valid plugin library outside the built-in folder."""
    return os.path.join(built("VMFER_TEST_PLUGIN_DIR"), "vmfer-probe.so")


def test_explicit_paths_and_vmfer_plugin_path():
    lib = probe_library()
    assert os.path.exists(lib), lib
    before = {p.id for p in vmfer.plugins()}
    extra = {p.id for p in vmfer.plugins(paths=[lib])} - before
    assert extra, "the library given as a path adds its plugins"
    assert {p.library for p in vmfer.plugins(paths=[lib])
            if p.id in extra} == {os.path.realpath(lib)}
    # the same library through VMFER_PLUGIN_PATH, and gone again without it
    os.environ["VMFER_PLUGIN_PATH"] = lib
    try:
        assert extra <= {p.id for p in vmfer.plugins()}
        assert vmfer.search_path()[-1] == lib
    finally:
        del os.environ["VMFER_PLUGIN_PATH"]
    assert not extra & {p.id for p in vmfer.plugins()}


def test_refused_libraries_are_listed_not_loaded():
    dup = os.path.join(built("VMFER_TEST_PLUGIN_DIR"), "duplicate-pendulum.so")
    listed = vmfer.plugins(paths=[dup])
    assert [p.library for p in listed if p.id == "pendulum"] != [dup]
    assert any(r.startswith(dup) and "pendulum" in r for r in vmfer.refusals())


def test_installed_package_finds_installed_plugins(tmp_path):
    build = os.path.normpath(os.path.join(vmfer.builtin_dir(), "..", "..", ".."))
    subprocess.run(["cmake", "--install", build, "--prefix", str(tmp_path)],
                   check=True, capture_output=True)
    site = tmp_path / "lib" / "python3" / "dist-packages"
    assert (site / "vmfer" / "__init__.py").exists()
    env = dict(os.environ, PYTHONPATH=str(site))
    env.pop("VMFER_PLUGIN_PATH", None)
    code = ("import vmfer; print(vmfer.builtin_dir()); "
            "print(' '.join(p.id for p in vmfer.plugins()))")
    out = subprocess.run([sys.executable, "-c", code], env=env, check=True,
                         capture_output=True, text=True, cwd=str(tmp_path))
    folder, ids = out.stdout.splitlines()
    assert os.path.realpath(folder).startswith(os.path.realpath(tmp_path))
    assert os.path.isdir(folder)
    for s in SAMPLERS:
        assert s in ids.split()
