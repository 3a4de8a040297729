"""Locate a package's share directory (config/, profiles/, data) in both installs.

With ``colcon build`` on a ROS install the data files are under the ament index prefix
(``share/<package>``). With this workspace's editable pip install, setuptools does not
install ``data_files``, so the source package directory (the one holding package.xml)
is used instead.
"""

from __future__ import annotations

import importlib
from pathlib import Path


def share_dir(package: str) -> Path:
    """The directory holding ``package``'s package.xml, config/ and profiles/."""
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            return Path(get_package_share_directory(package))
        except (PackageNotFoundError, KeyError, ValueError, OSError):
            pass
    except ImportError:  # pragma: no cover - ament_index_python ships with rclpy
        pass
    module = importlib.import_module(package)
    src = Path(module.__file__).resolve().parent.parent
    if (src / "package.xml").exists():
        return src
    raise FileNotFoundError(f"cannot find the share directory of {package}")


def config_file(package: str, name: str) -> Path:
    """``share_dir(package)/config/name``, checked to exist."""
    path = share_dir(package) / "config" / name
    if not path.exists():
        raise FileNotFoundError(f"{package} has no config file {name} ({path})")
    return path
