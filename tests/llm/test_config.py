"""Where the LLM configuration comes from."""

from __future__ import annotations

from pathlib import Path

import pytest

from freemotion.llm import LLMConfig, LLMConfigError, config_file_path, resolve_config


def write_config(home: Path, text: str) -> Path:
    path = home / ".config" / "freemotion" / "config.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_nothing_configured_means_builtin():
    config, source = resolve_config(None)
    assert (config.spec, source) == ("builtin", "default")
    assert config.cache and config.timeout_s == 120 and config.max_retries == 4


def test_priority_cli_then_env_then_file(clean_env, monkeypatch):
    path = write_config(clean_env, 'llm = "anthropic:claude-from-file"\n')
    config, source = resolve_config(None)
    assert (config.spec, source) == ("anthropic:claude-from-file", f"config file {path}")
    monkeypatch.setenv("FREEMOTION_LLM", "ollama:from-env")
    assert resolve_config(None)[0].spec == "ollama:from-env"
    assert resolve_config(None)[1] == "env FREEMOTION_LLM"
    config, source = resolve_config("openai:from-cli")
    assert (config.spec, source) == ("openai:from-cli", "cli")


def test_provider_table_applies_to_its_prefix(clean_env):
    write_config(
        clean_env,
        """
llm = "openai:gpt-4o"
llm_cache_dir = "~/my-cache"
[openai]
base_url = "http://localhost:8000/v1"
api_key = "sk-file-key-1234"
timeout_s = 30
max_retries = 1
[anthropic]
base_url = "http://elsewhere"
[agents]
whatever = 1
""",
    )
    config, _ = resolve_config(None)
    assert config.base_url == "http://localhost:8000/v1"
    assert config.api_key == "sk-file-key-1234"
    assert (config.timeout_s, config.max_retries) == (30.0, 1)
    assert config.cache_dir == clean_env / "my-cache"
    other, _ = resolve_config("anthropic:claude-x")
    assert other.base_url == "http://elsewhere" and other.api_key is None


def test_environment_beats_the_file_for_key_and_base_url(clean_env, monkeypatch):
    write_config(clean_env, '[openai]\nbase_url = "http://file/v1"\napi_key = "sk-file-key-1234"\n')
    monkeypatch.setenv("OPENAI_API_KEY", "sk-env-key-5678")
    monkeypatch.setenv("OPENAI_BASE_URL", "http://env/v1")
    config, _ = resolve_config("openai:m")
    assert config.api_key is None and config.base_url is None  # the backend reads the environment


def test_api_key_is_hidden_from_repr():
    config = LLMConfig(spec="openai:m", api_key="sk-test-SECRET123")
    assert "SECRET123" not in repr(config) and "SECRET123" not in str(config)


def test_no_cache(clean_env, monkeypatch):
    assert resolve_config("openai:m", cli_no_cache=True)[0].cache is False
    write_config(clean_env, "llm_cache = false\n")
    assert resolve_config("openai:m")[0].cache is False
    write_config(clean_env, "")
    monkeypatch.setenv("FREEMOTION_NO_CACHE", "1")
    assert resolve_config("openai:m")[0].cache is False


def test_freemotion_config_variable(tmp_path, monkeypatch):
    path = tmp_path / "elsewhere.toml"
    path.write_text('llm = "ollama:x"\n')
    monkeypatch.setenv("FREEMOTION_CONFIG", str(path))
    assert config_file_path() == path
    assert resolve_config(None)[0].spec == "ollama:x"
    monkeypatch.setenv("FREEMOTION_CONFIG", str(tmp_path / "missing.toml"))
    with pytest.raises(LLMConfigError, match="FREEMOTION_CONFIG"):
        resolve_config(None)


def test_bad_files_are_config_errors(clean_env):
    path = write_config(clean_env, "llm = \n")
    with pytest.raises(LLMConfigError, match="not valid TOML") as info:
        resolve_config(None)
    assert str(path) in str(info.value)
    write_config(clean_env, "llm = 3\n")
    with pytest.raises(LLMConfigError, match="llm in"):
        resolve_config(None)
    write_config(clean_env, '[openai]\napi_key = 12345678\n')
    with pytest.raises(LLMConfigError, match="openai.api_key") as info:
        resolve_config("openai:m")
    assert "12345678" not in str(info.value)
    write_config(clean_env, "[openai]\nmax_retries = true\n")
    with pytest.raises(LLMConfigError, match="max_retries"):
        resolve_config("openai:m")


def test_invalid_values():
    with pytest.raises(LLMConfigError):
        LLMConfig(timeout_s=0)
    with pytest.raises(LLMConfigError):
        LLMConfig(max_retries=-1)
