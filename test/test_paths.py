"""Tests of trajga_ros.io.paths: the config folder is found from an install or the checkout."""

from __future__ import annotations

from pathlib import Path
import sys
import types

import pytest
from trajga_ros.io import paths


def _fake_ament(monkeypatch: pytest.MonkeyPatch, share: Path | Exception) -> None:
    module = types.ModuleType('ament_index_python.packages')

    class PackageNotFoundError(KeyError):
        pass

    def get_package_share_directory(name: str) -> str:
        assert name == 'trajga_ros'
        if isinstance(share, Exception):
            raise share
        return str(share)

    module.PackageNotFoundError = PackageNotFoundError
    module.get_package_share_directory = get_package_share_directory
    monkeypatch.setitem(sys.modules, 'ament_index_python.packages', module)


def test_config_of_the_checkout_holds_the_scenarios() -> None:
    scenarios = paths.config_path('scenarios')
    assert (scenarios / 'paper_one_obstacle_neg.yaml').is_file()
    assert paths.config_path('scenarios', 'x.yaml') == scenarios / 'x.yaml'


def test_ament_index_comes_first(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    (tmp_path / 'config').mkdir()
    _fake_ament(monkeypatch, tmp_path)
    assert paths.share_directory() == tmp_path


@pytest.mark.parametrize('failure', [None, OSError('AMENT_PREFIX_PATH is not set')],
                         ids=['not_installed', 'not_sourced'])
def test_falls_back_to_prefix_then_checkout(monkeypatch: pytest.MonkeyPatch, tmp_path: Path,
                                            failure: Exception | None) -> None:
    if failure is None:
        monkeypatch.setitem(sys.modules, 'ament_index_python.packages', None)
    else:
        _fake_ament(monkeypatch, failure)
    monkeypatch.setattr(sys, 'prefix', str(tmp_path))
    assert paths.share_directory() == paths._SOURCE_ROOT
    share = tmp_path / 'share' / 'trajga_ros'
    (share / 'config').mkdir(parents=True)
    assert paths.share_directory() == share


def test_nothing_found_lists_every_place(monkeypatch: pytest.MonkeyPatch,
                                         tmp_path: Path) -> None:
    _fake_ament(monkeypatch, tmp_path / 'ament')  # found, but without config/
    monkeypatch.setattr(sys, 'prefix', str(tmp_path / 'prefix'))
    monkeypatch.setattr(paths, '_SOURCE_ROOT', tmp_path / 'checkout')
    with pytest.raises(FileNotFoundError) as caught:
        paths.share_directory()
    for place in ('ament', 'prefix', 'checkout'):
        assert str(tmp_path / place) in str(caught.value)
