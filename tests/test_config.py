import pytest

from seriate.config import Config, load_config
from seriate.errors import ConfigError


def test_defaults_are_valid():
    cfg = load_config()
    assert cfg.world.n_cups == 5
    assert isinstance(cfg, Config)


def test_toml_and_overrides(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('[world]\nn_cups = 3\n[model.assemblies]\ntau = 0.5\n')
    cfg = load_config(f, {"demo.strategy": "pot"})
    assert (cfg.world.n_cups, cfg.model.assemblies.tau, cfg.demo.strategy) == (3, 0.5, "pot")


@pytest.mark.parametrize(
    "key,value,needle",
    [
        ("world.n_cups", 0, "world.n_cups"),
        ("world.n_cups", 20, "2 <= x <= 8"),
        ("demo.strategy", "juggle", "one of"),
        ("model.assemblies.tau", 1.0, "x < 1.0"),
        ("model.assemblies.eta", 0.0, "0.0 < x"),
        ("world.n_cups", "five", "whole number"),
    ],
)
def test_bad_values_name_the_field(key, value, needle):
    with pytest.raises(ConfigError) as err:
        load_config(overrides={key: value})
    assert needle in str(err.value)
    assert key.split(".")[-1] in str(err.value)


def test_bad_toml(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[world\nn_cups=")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(f)
    f.write_text("[world]\ncups = 3\n")
    with pytest.raises(ConfigError, match="unknown configuration key 'world.cups'"):
        load_config(f)
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "missing.toml")
    f.write_bytes('title = "café"\n[world]\nn_cups = 4\n'.encode("latin-1"))  # not UTF-8
    with pytest.raises(ConfigError, match=r"not UTF-8 text \(byte 0xe9 at offset 12\)"):
        load_config(f)
    with pytest.raises(ConfigError, match="cannot read"):
        load_config(tmp_path)  # a directory


def test_config_command_lists_every_setting_and_checks_files(tmp_path, capsys):
    from seriate.cli import main

    assert main(["config"]) == 0
    out = capsys.readouterr().out
    assert "world.n_cups = 5  (2 <= x <= 8)" in out
    assert "model.assemblies.tau" in out
    bad = tmp_path / "bad.toml"
    bad.write_text("[world]\nn_cups = 9\n")
    assert main(["config", "--config", str(bad)]) == 2
    assert "world.n_cups = 9 is out of range" in capsys.readouterr().err
    bad.write_bytes(b"[world]\nn_cups = 4  # \xff\n")
    assert main(["config", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("seriate config: error: ") and "not UTF-8" in err and len(err.splitlines()) == 1
